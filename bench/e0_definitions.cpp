// How the critical cell size of a cov-study depends on the E0 definition and the number of seeds,
// from the study's stored curves (no simulation). For Jimenez's N_c (docs/validation/jimenez.md).
//
//   demcal_e0_definitions STUDY_DIR [THRESHOLD]
//
// STUDY_DIR is a cov-study's output folder (its study.toml names the database and the runs).
// Prints a markdown table: per definition and N, n, the mean and cov_ci = t S/(sqrt(n) mean);
// then the critical N per definition (the smallest tested N from which cov_ci stays below the
// threshold, default 0.05), and the same with the first 3 and 5 seeds only.
#include <gsl/gsl_fit.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <string>
#include <vector>

#include "curve_metrics.hpp"
#include "registry.hpp"
#include "report.hpp"
#include "run_h5.hpp"
#include "statistics.hpp"

using namespace demcal;

namespace {

struct Curve {
  std::vector<double> eps, q;
};

Curve up_to(const std::vector<CurveRow>& rows, double max_strain) {
  Curve c;
  for (const CurveRow& r : rows)
    if (r.axial_strain <= max_strain + 1e-12) c.eps.push_back(r.axial_strain), c.q.push_back(r.q_pa);
  return c;
}

double hyperbolic_e0(const std::vector<CurveRow>& rows, double max_strain) {
  const Curve c = up_to(rows, max_strain);
  const HyperbolicFit f = fit_hyperbolic(c.eps, c.q);
  return f.ok ? f.E0_pa : NAN;
}

// The slope of q against eps through the origin over eps <= max_strain (GSL): an initial tangent
// that no hyperbola shapes.
double initial_slope(const std::vector<CurveRow>& rows, double max_strain) {
  const Curve c = up_to(rows, max_strain);
  if (c.eps.size() < 2) return NAN;
  double slope = 0, cov = 0, sumsq = 0;
  gsl_fit_mul(c.eps.data(), 1, c.q.data(), 1, c.eps.size(), &slope, &cov, &sumsq);
  return slope;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: demcal_e0_definitions STUDY_DIR [THRESHOLD]\n");
    return 2;
  }
  const double threshold = argc > 2 ? std::atof(argv[2]) : 0.05;
  const StudyFile study = read_study_file(argv[1]);
  Registry registry(study.info.db_path);
  struct Definition {
    std::string name;
    double (*value)(const StoredRun&, const std::vector<CurveRow>&);
  };
  const std::vector<Definition> definitions = {
      {"E0, hyperbola over the whole curve (stored)", [](const StoredRun& run, const std::vector<CurveRow>&) { return run.scalars.E0_pa; }},
      {"E0, hyperbola to 5 %", [](const StoredRun&, const std::vector<CurveRow>& r) { return hyperbolic_e0(r, 0.05); }},
      {"E0, hyperbola to 2 %", [](const StoredRun&, const std::vector<CurveRow>& r) { return hyperbolic_e0(r, 0.02); }},
      {"initial slope to 1 %", [](const StoredRun&, const std::vector<CurveRow>& r) { return initial_slope(r, 0.01); }},
      {"E50 (stored)", [](const StoredRun& run, const std::vector<CurveRow>&) { return run.scalars.E50_pa; }},
  };
  // value[definition][N] over runs in seed order.
  std::vector<std::map<long, std::vector<double>>> value(definitions.size());
  for (const std::string& key : study.run_keys) {
    const auto run = registry.find_run(key);
    if (!run || !run->outcome.ok()) continue;
    const RunFile f = read_run_h5(registry.curve_path(key));
    for (size_t d = 0; d < definitions.size(); ++d) value[d][run->particles].push_back(definitions[d].value(*run, f.curve));
  }
  std::printf("| definition | N | n | mean (MPa) | cov_ci |\n|---|---|---|---|---|\n");
  auto critical_of = [&](const std::map<long, std::vector<double>>& by_n, size_t seeds) {
    std::vector<long> sizes;
    std::vector<double> covs;
    for (const auto& [n, v] : by_n) {
      std::vector<double> first(v.begin(), v.begin() + static_cast<long>(std::min(seeds, v.size())));
      sizes.push_back(n);
      covs.push_back(sample_stats(first).cov_ci);
    }
    return critical_size(sizes, {covs}, threshold);
  };
  for (size_t d = 0; d < definitions.size(); ++d)
    for (const auto& [n, v] : value[d]) {
      const SampleStats s = sample_stats(v);
      std::printf("| %s | %ld | %d | %.3f | %.1f %% |\n", definitions[d].name.c_str(), n, s.n, 1e-6 * s.mean, 100 * s.cov_ci);
    }
  std::printf("\n| definition | seeds | critical N (cov_ci < %.0f %%) |\n|---|---|---|\n", 100 * threshold);
  for (size_t d = 0; d < definitions.size(); ++d) {
    const auto c = critical_of(value[d], 1000);
    std::printf("| %s | all | %s |\n", definitions[d].name.c_str(), c ? std::to_string(*c).c_str() : "none");
  }
  for (size_t seeds : {3, 5})
    for (size_t d = 0; d < definitions.size(); ++d) {
      const auto c = critical_of(value[d], seeds);
      std::printf("| %s | first %zu | %s |\n", definitions[d].name.c_str(), seeds, c ? std::to_string(*c).c_str() : "none");
    }
  return 0;
}
