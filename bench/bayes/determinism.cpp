// Is the Bayesian calibration bit-for-bit repeatable on a problem the size of the Toyoura and
// Karlsruhe ones (3 parameters, 3 targets, 9 summaries)? An analytic stand-in (hyperbolic q with a
// dilation line per confining stress, packing noise per run) runs bayes_calibrate --repeats times
// in one process and prints a hash of every run's design point and of the chains each time; run it
// twice to compare processes too. Any difference is a nondeterminism in the method (BLAS, TBB,
// hidden state in OpenTURNS), not in the DEM, which this leaves out.
//   demcal_bayes_determinism [--repeats 3] [--rounds 3]
#include <cstdio>
#include <cstring>
#include <random>
#include <string>
#include <vector>

#include "bayes.hpp"
#include "summaries.hpp"
#include "vec3.hpp"

using namespace demcal;

namespace {

// Three curves at 50, 200, 400 kPa: phi in [20, 45] deg, E in [10, 200] MPa (log), dilation rate in [0, 0.5].
std::vector<double> summaries_at(const std::vector<double>& u, uint64_t stream) {
  const double phi = (20 + 25 * u[0]) * kPi / 180, young = 10e6 * std::pow(20.0, u[1]), dil = 0.5 * u[2];
  std::mt19937_64 rng(stream);
  std::normal_distribution<double> g(0, 1);
  std::vector<double> all;
  for (double s3 : {50e3, 200e3, 400e3}) {
    const double qf = 2 * s3 * std::sin(phi) / (1 - std::sin(phi)), e = young * std::sqrt(s3 / 100e3);
    const double shift = std::exp(0.04 * g(rng));
    std::vector<double> eps, q, ev;
    for (int i = 1; i <= 40; ++i) {
      eps.push_back(0.005 * i);
      q.push_back(shift * std::exp(0.01 * g(rng)) * eps.back() / (1 / e + eps.back() / qf));
      ev.push_back(0.2 * eps.back() - dil * std::max(0.0, eps.back() - 0.02) + 0.001 * g(rng));
    }
    const std::vector<double> s = curve_summaries(eps, q, ev);
    all.insert(all.end(), s.begin(), s.end());
  }
  return all;
}

uint64_t fnv(uint64_t h, const void* p, size_t n) {
  const unsigned char* c = static_cast<const unsigned char*>(p);
  for (size_t i = 0; i < n; ++i) h = (h ^ c[i]) * 0x100000001b3ULL;
  return h;
}
}  // namespace

int main(int argc, char** argv) {
  int repeats = 3, rounds = 3;
  for (int i = 1; i + 1 < argc; i += 2) {
    if (!std::strcmp(argv[i], "--repeats")) repeats = std::atoi(argv[i + 1]);
    else if (!std::strcmp(argv[i], "--rounds")) rounds = std::atoi(argv[i + 1]);
  }
  BayesProblem pr;
  pr.dimension = 3;
  for (int t = 0; t < 3; ++t)
    for (const std::string& n : curve_summary_names(true)) pr.summary_names.push_back(n + std::to_string(t)), pr.summary_block.push_back(t);
  pr.observed = summaries_at({0.6, 0.4, 0.5}, 12345);
  pr.noise_floor_variance.assign(pr.observed.size(), 0.0);
  const BatchSimulator sim = [](const std::vector<RunRequest>& req) {
    std::vector<RunResult> out;
    for (const RunRequest& r : req) out.push_back({true, "ok", summaries_at(r.unit, 1000 + static_cast<uint64_t>(r.seed_index))});
    return out;
  };
  for (int k = 0; k < repeats; ++k) {
    BayesOptions o;
    o.seed = 1001;
    o.max_rounds = rounds;
    const BayesResult res = bayes_calibrate(pr, sim, o);
    uint64_t design = 0xcbf29ce484222325ULL, chains = 0xcbf29ce484222325ULL;
    for (const DesignPoint& d : res.design) design = fnv(design, d.request.unit.data(), d.request.unit.size() * sizeof(double));
    for (const auto& c : res.chains.chains)
      for (const auto& x : c) chains = fnv(chains, x.data(), x.size() * sizeof(double));
    std::printf("repeat %d: %ld runs, design %016llx, chains %016llx, q50 %.17g %.17g %.17g\n", k + 1, res.runs,
                static_cast<unsigned long long>(design), static_cast<unsigned long long>(chains), res.posterior[0].q50,
                res.posterior[1].q50, res.posterior[2].q50);
    std::fflush(stdout);
  }
  return 0;
}
