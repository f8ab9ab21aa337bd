#include "model_comparison.hpp"

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>

#include "spec.hpp"

namespace fs = std::filesystem;

namespace demcal {

ModelVariant parse_model_variant(const std::string& flag) {
  const size_t eq = flag.find('='), comma = flag.find(',', eq == std::string::npos ? 0 : eq);
  if (eq == std::string::npos || eq == 0 || comma == std::string::npos || comma == eq + 1 || comma + 1 == flag.size())
    throw SpecError("--variant " + flag + ": expected NAME=CALIBRATION_DIR,PREDICTION_DIR");
  return {flag.substr(0, eq), flag.substr(eq + 1, comma - eq - 1), flag.substr(comma + 1)};
}

double interval_score(double low, double high, double y, double alpha) {
  return (high - low) + (2 / alpha) * std::max(0.0, low - y) + (2 / alpha) * std::max(0.0, y - high);
}

namespace {

constexpr double kAlpha = 0.1;  // the 90 % band

// One line of predictive.csv: the target's path (quoted when it holds a comma or a quote), then
// numbers; an empty cell (no measured eps_v) or "nan" (no usable run) is NaN.
struct BandRow {
  std::string target;
  std::vector<double> values;  // confining_pa, axial_strain, q_lab_pa, q05, q50, q95, ev_lab, ev05, ev50, ev95
};
BandRow parse_band_row(const std::string& line, const std::string& where) {
  BandRow row;
  size_t i = 0;
  if (!line.empty() && line[0] == '"') {
    for (i = 1; i < line.size(); ++i) {
      if (line[i] == '"' && i + 1 < line.size() && line[i + 1] == '"') row.target += '"', ++i;
      else if (line[i] == '"') break;
      else row.target += line[i];
    }
    i = line.find(',', i);
  } else {
    i = line.find(',');
    row.target = line.substr(0, i);
  }
  while (i != std::string::npos) {
    const size_t next = line.find(',', i + 1);
    const std::string cell = line.substr(i + 1, next == std::string::npos ? std::string::npos : next - i - 1);
    char* end = nullptr;
    const double v = cell.empty() ? NAN : std::strtod(cell.c_str(), &end);
    if (!cell.empty() && *end != '\0') throw SpecError(where + ": expected a number, got '" + cell + "'");
    row.values.push_back(v);
    i = next;
  }
  if (row.values.size() != 10) throw SpecError(where + ": expected 11 cells as in the header, got " + std::to_string(row.values.size() + 1));
  return row;
}

std::vector<HeldOutScore> held_out_scores(const std::string& dir) {
  const std::string path = (fs::path(dir) / "predictive.csv").string();
  std::ifstream in(path);
  if (!in) throw SpecError(path + ": missing (expected the predictive.csv of a `demcal predict` folder)");
  const std::string header = "target,confining_pa,axial_strain,q_lab_pa,q05_pa,q50_pa,q95_pa,ev_lab,ev05,ev50,ev95";
  std::string line;
  if (!std::getline(in, line) || line != header) throw SpecError(path + ":1: expected the header " + header);
  // Rows in file order, one test after another.
  struct Rows {
    std::string target;
    double confining_pa;
    std::vector<std::vector<double>> rows;
  };
  std::vector<Rows> tests;
  for (int n = 2; std::getline(in, line); ++n) {
    if (line.empty()) continue;
    BandRow r = parse_band_row(line, path + ":" + std::to_string(n));
    const double p = r.values[0];
    if (tests.empty() || tests.back().target != r.target || tests.back().confining_pa != p) tests.push_back({r.target, p, {}});
    tests.back().rows.push_back(std::move(r.values));
  }
  if (tests.empty()) throw SpecError(path + ": no rows");
  std::vector<HeldOutScore> out;
  for (const Rows& test : tests) {
    HeldOutScore s;
    s.target = test.target, s.confining_pa = test.confining_pa;
    s.points = static_cast<int>(test.rows.size());
    double q_peak_lab = 0, q_peak_model = 0;
    for (const auto& r : test.rows) q_peak_lab = std::max(q_peak_lab, r[2]), q_peak_model = std::max(q_peak_model, r[4]);
    if (!(q_peak_lab > 0)) throw SpecError(fmt::format("{}: {} has no positive measured q to scale its score by", path, test.target));
    int ev_points = 0;
    for (const auto& r : test.rows) {
      // A band that is NaN (no usable run) holds nothing and scores as missing by the whole measured value.
      const double q = r[2], lo = std::isfinite(r[3]) ? r[3] : INFINITY, hi = std::isfinite(r[5]) ? r[5] : -INFINITY;
      s.q_coverage += (q >= lo && q <= hi) / static_cast<double>(s.points);
      s.q_score += (std::isfinite(r[3]) && std::isfinite(r[5]) ? interval_score(lo, hi, q, kAlpha) : (2 / kAlpha) * std::abs(q)) /
                   q_peak_lab / s.points;
      const double ev = r[6];
      if (std::isfinite(ev)) {
        ++ev_points;
        const bool band = std::isfinite(r[7]) && std::isfinite(r[9]);
        s.ev_coverage += band && ev >= r[7] && ev <= r[9];
        s.ev_score += band ? interval_score(r[7], r[9], ev, kAlpha) : (2 / kAlpha) * std::abs(ev);
      }
    }
    s.ev_coverage = ev_points ? s.ev_coverage / ev_points : NAN;
    s.ev_score = ev_points ? s.ev_score / ev_points : NAN;
    s.q_peak_error = q_peak_model / q_peak_lab - 1;
    const auto& last = test.rows.back();
    s.ev_end_error = last[8] - last[6];
    out.push_back(s);
  }
  return out;
}

void read_calibration(const std::string& dir, VariantScore& v) {
  const std::string path = (fs::path(dir) / "posterior.json").string();
  std::ifstream in(path);
  if (!in) throw SpecError(path + ": missing (expected the posterior.json of a `demcal calibrate --method bayes` folder)");
  try {
    const nlohmann::json j = nlohmann::json::parse(in);
    const auto& check = j.at("model_check");
    v.fit_p = check.at("p_value").get<double>();
    v.model_error = check.at("model_error").get<bool>();
    v.converged = j.at("converged").get<bool>();
    v.dem_runs = j.at("dem_runs").get<long>();
    for (const auto& s : j.at("summaries")) {
      const double var = std::pow(s.at("emulator_sd_at_map").get<double>(), 2) +
                         std::pow(s.at("packing_noise_sd").get<double>(), 2) * s.at("likelihood_scale_factor").get<double>();
      v.misfits.push_back({s.at("name").get<std::string>(),
                           (s.at("observed").get<double>() - s.at("emulated_at_map").get<double>() - s.value("mean_curve_offset", 0.0)) /
                               std::sqrt(var)});
    }
  } catch (const nlohmann::json::exception& e) {
    throw SpecError(path + ": not a calibration's posterior.json (" + e.what() + ")");
  }
}

double mean_of(const std::vector<HeldOutScore>& tests, double HeldOutScore::*m) {
  double s = 0;
  int n = 0;
  for (const HeldOutScore& t : tests)
    if (std::isfinite(t.*m)) s += t.*m, ++n;
  return n ? s / n : NAN;
}

}  // namespace

std::vector<VariantScore> compare_models(const std::vector<ModelVariant>& variants) {
  if (variants.size() < 2) throw SpecError("compare-models: name two or more --variant");
  std::vector<VariantScore> out;
  for (const ModelVariant& m : variants) {
    for (const VariantScore& o : out)
      if (o.variant.name == m.name) throw SpecError("--variant " + m.name + ": two variants of one name");
    VariantScore v;
    v.variant = m;
    read_calibration(m.calibration_dir, v);
    v.tests = held_out_scores(m.prediction_dir);
    if (!out.empty()) {
      const auto& ref = out.front().tests;
      bool same = ref.size() == v.tests.size();
      for (size_t i = 0; same && i < ref.size(); ++i)
        same = ref[i].target == v.tests[i].target && ref[i].confining_pa == v.tests[i].confining_pa && ref[i].points == v.tests[i].points;
      if (!same)
        throw SpecError(fmt::format("--variant {}: {} predicts other tests than {} does ({} and {} tests); scores compare only on "
                                    "the same held-out tests",
                                    m.name, (fs::path(m.prediction_dir) / "predictive.csv").string(), out.front().variant.name,
                                    v.tests.size(), ref.size()));
    }
    int q_in = 0, q_n = 0, ev_n = 0;
    double ev_in = 0;
    for (const HeldOutScore& t : v.tests) {
      q_in += static_cast<int>(std::lround(t.q_coverage * t.points)), q_n += t.points;
      if (std::isfinite(t.ev_coverage)) ev_in += t.ev_coverage * t.points, ev_n += t.points;
    }
    v.q_coverage = static_cast<double>(q_in) / q_n;
    v.ev_coverage = ev_n ? ev_in / ev_n : NAN;
    v.q_score = mean_of(v.tests, &HeldOutScore::q_score);
    v.ev_score = mean_of(v.tests, &HeldOutScore::ev_score);
    out.push_back(std::move(v));
  }
  // Ranks on each score (1 best); the mean of the two orders the variants.
  auto rank_by = [&](double VariantScore::*m) {
    std::vector<double> r(out.size(), 0);
    for (size_t i = 0; i < out.size(); ++i) {
      if (!std::isfinite(out[i].*m)) return std::vector<double>();
      for (size_t k = 0; k < out.size(); ++k) r[i] += out[k].*m < out[i].*m;
      r[i] += 1;
    }
    return r;
  };
  const std::vector<double> rq = rank_by(&VariantScore::q_score), rev = rank_by(&VariantScore::ev_score);
  for (size_t i = 0; i < out.size(); ++i) out[i].mean_rank = rev.empty() ? rq[i] : 0.5 * (rq[i] + rev[i]);
  std::stable_sort(out.begin(), out.end(), [](const VariantScore& a, const VariantScore& b) {
    return a.mean_rank != b.mean_rank ? a.mean_rank < b.mean_rank : a.q_score < b.q_score;
  });
  for (size_t i = 0; i < out.size(); ++i) out[i].rank = static_cast<int>(i + 1);
  return out;
}

}  // namespace demcal
