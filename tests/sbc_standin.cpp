// Simulation-based calibration of the Bayesian calibration (BAYES.md 3) on an analytic stand-in for
// the DEM: a drained triaxial curve q = eps / (1/E + eps/q_f), q_f = 2 sigma3 sin(phi) / (1 - sin(phi)),
// sigma3 = 100 kPa, at 16 strains to 8 %; each "run" draws packing noise, a fully correlated 4 %
// shift of the curve and 1 % independent noise per point. Truths (phi, E) are drawn from the prior
// (phi in [20, 40] degrees, E in [10, 40] MPa); the "lab" curve is one realisation at the truth; the
// whole production calibration (bayes_calibrate: replicates, maximin design, emulators, MCMC,
// sequential design) runs on the summaries of curve_summaries. Coverage of the nominal 90 %
// intervals must fall in the exact binomial 95 % band for the number of truths, and so must the
// 50 % intervals' coverage, and the ranks of the truths among the draws must be uniform (chi-square
// on 10 bins, p > 0.01).
// With --conditions the confining stress is a control input (BAYES.md's eta(x, theta)): four tests
// at 50, 100, 200 and 400 kPa, E = E_ref (sigma3 / 100 kPa)^0.5, each run one test, one emulator
// per summary over (phi, E_ref, log sigma3); besides the parameters' coverage, a new test at 141
// kPa (between the calibrated ones) and at 283 kPa is predicted from the posterior
// (predict_at_conditions) and its 90 % predictive interval must hold the new test's summaries as
// often as the binomial band allows.
//   demcal_sbc [--truths K] [--negative-control] [--student-t] [--no-emulator-variance] [--conditions]
//              [--heteroscedastic] [--noise-varies] [--rounds N] [--batch N] [--truth-seed N] [--noise-map]
// (--rounds and --batch: the sequential design's limits, for studies of them; --truth-seed: another
// set of truths and noise draws than the default 2024's, to tell a method's fault from a draw.)
// (--student-t: the Student-t noise model instead of the default inflated normal; it over-covers.
// --report-only: print the coverage and exit 0 whatever it is, for the sanitizer job, where a few
// truths exercise the code and are too few for the gate.)
// The negative control leaves the packing noise out of the likelihood; it must fail the same gate
// (exit 0 when it does), which shows the gate can fail.
#include <gsl/gsl_cdf.h>
#include <gsl/gsl_statistics_double.h>
#include <openturns/OT.hxx>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <random>
#include <string>
#include <vector>

#include "bayes.hpp"
#include "summaries.hpp"
#include "vec3.hpp"

using namespace demcal;

namespace {

// --heteroscedastic: the packing noise grows across the box with friction, the shift's sd from 2 %
// at 20 degrees to 6 % at 40 and the points' from 0.5 % to 1.5 %, so that the replicates at the
// box centre measure it right only there.
bool heteroscedastic = false;
uint64_t stream_salt = 0;  // --truth-seed: another set of truths and noise draws (0 for the default 2024)

std::vector<double> noisy_summaries(const std::vector<double>& u, uint64_t stream, double s3 = 100e3, double modulus_exponent = 0) {
  const double phi = (20 + 20 * u[0]) * kPi / 180, young = (10e6 + 30e6 * u[1]) * std::pow(s3 / 100e3, modulus_exponent);
  const double qf = 2 * s3 * std::sin(phi) / (1 - std::sin(phi));
  const double noise_scale = heteroscedastic ? 0.5 + u[0] : 1.0;
  std::mt19937_64 rng(stream);
  std::normal_distribution<double> g(0, 1);
  const double shift = std::exp(0.04 * noise_scale * g(rng));
  std::vector<double> eps, q;
  for (int i = 1; i <= 16; ++i) {
    eps.push_back(0.005 * i);
    q.push_back(shift * std::exp(0.01 * noise_scale * g(rng)) * eps.back() / (1 / young + eps.back() / qf));
  }
  return curve_summaries(eps, q, {});
}

// The control-input stand-in's tests, and the ones predicted from its posterior.
const std::vector<double> kStresses = {50e3, 100e3, 200e3, 400e3};
const std::vector<double> kNewStresses = {141.4e3, 282.8e3};
constexpr double kExponent = 0.5;
double stress_condition(double s3) { return std::log(s3 / 50e3) / std::log(8.0); }

uint64_t stream_of(int truth, long seed_index) {  // splitmix64 of (truth, run)
  uint64_t z = static_cast<uint64_t>(truth) * 0x100000000ULL + static_cast<uint64_t>(seed_index + 7) + 0x9E3779B97F4A7C15ULL + stream_salt;
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  return z ^ (z >> 31);
}

// --noise-map: one run's noise at nine points of the box (2000 draws each): the summaries' sd, their
// correlation, and the sd of log E50 - log q_peak, the combination that reads the modulus once the
// shared shift cancels. The replicates measure it at the centre only.
void print_noise_map() {
  std::printf("u_friction u_modulus  sd(log q_peak) sd(log E50) correlation sd(log E50 - log q_peak)\n");
  for (double a : {0.1, 0.5, 0.9})
    for (double b : {0.1, 0.5, 0.9}) {
      const int n = 2000;
      std::vector<double> q_peak(n), e50(n);
      for (int k = 0; k < n; ++k) {
        const std::vector<double> v = noisy_summaries({a, b}, stream_of(99999, k));
        q_peak[k] = v[0], e50[k] = v[1];
      }
      const double v0 = gsl_stats_variance(q_peak.data(), 1, n), v1 = gsl_stats_variance(e50.data(), 1, n);
      const double c = gsl_stats_covariance(q_peak.data(), 1, e50.data(), 1, n), vd = v0 + v1 - 2 * c;
      std::printf("%10.1f %9.1f  %14.4f %11.4f %11.3f %24.4f\n", a, b, std::sqrt(v0), std::sqrt(v1), c / std::sqrt(v0 * v1), std::sqrt(vd));
    }
}

struct Band {
  double low, high;
};
// Exact two-sided 95 % binomial acceptance band for a coverage p over k trials.
Band binomial_band(double p, int k) {
  int lo = 0, hi = k;
  while (lo < k && gsl_cdf_binomial_P(lo, p, k) < 0.025) ++lo;
  while (hi > 0 && gsl_cdf_binomial_Q(hi - 1, p, k) < 0.025) --hi;  // P(X >= hi) >= 0.025
  return {static_cast<double>(lo) / k, static_cast<double>(hi) / k};
}
}  // namespace

int main(int argc, char** argv) {
  int truths = 200;
  bool negative = false, student = false, plain = false, report_only = false, conditions = false, noise_varies = false;
  int rounds = -1, batch = -1, posterior_replicates = 0;  // -1: BayesOptions' defaults
  uint64_t truth_seed = 2024;
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--truths") && i + 1 < argc) truths = std::atoi(argv[++i]);
    else if (!std::strcmp(argv[i], "--negative-control")) negative = true;
    else if (!std::strcmp(argv[i], "--student-t")) student = true;
    else if (!std::strcmp(argv[i], "--no-emulator-variance")) plain = true;
    else if (!std::strcmp(argv[i], "--report-only")) report_only = true;
    else if (!std::strcmp(argv[i], "--conditions")) conditions = true;
    else if (!std::strcmp(argv[i], "--heteroscedastic")) heteroscedastic = true;
    else if (!std::strcmp(argv[i], "--noise-varies")) noise_varies = true;
    else if (!std::strcmp(argv[i], "--rounds") && i + 1 < argc) rounds = std::atoi(argv[++i]);
    else if (!std::strcmp(argv[i], "--batch") && i + 1 < argc) batch = std::atoi(argv[++i]);
    else if (!std::strcmp(argv[i], "--posterior-replicates") && i + 1 < argc) posterior_replicates = std::atoi(argv[++i]);
    else if (!std::strcmp(argv[i], "--truth-seed") && i + 1 < argc) truth_seed = std::strtoull(argv[++i], nullptr, 10);
    else if (!std::strcmp(argv[i], "--noise-map")) {
      print_noise_map();
      return 0;
    } else {
      std::fprintf(stderr, "usage: demcal_sbc [--truths K] [--negative-control] [--student-t] [--no-emulator-variance] [--report-only] "
                           "[--conditions] [--heteroscedastic] [--noise-varies] [--rounds N] [--batch N] [--posterior-replicates N] [--truth-seed N] [--noise-map]\n");
      return 2;
    }
  }
  if (truths < 1) {
    std::fprintf(stderr, "demcal_sbc: --truths must be at least 1\n");
    return 2;
  }
  OT::Log::Show(OT::Log::NONE);
  const auto start = std::chrono::steady_clock::now();
  stream_salt = truth_seed == 2024 ? 0 : truth_seed * 0x2545F4914F6CDD1DULL;
  std::mt19937_64 prior(truth_seed);
  std::uniform_real_distribution<double> u01(0, 1);
  int cover90[2] = {0, 0}, cover50[2] = {0, 0}, joint90 = 0;
  int half_truths[2] = {0, 0}, half_cover90[2][2] = {{0, 0}, {0, 0}};  // by the truth's friction half of the box, per parameter
  std::vector<int> ranks[2];
  double width[2] = {0, 0};
  int predicted90[2][2] = {{0, 0}, {0, 0}};  // per new condition, per summary
  long runs = 0, rounds_run = 0;
  for (int t = 0; t < truths; ++t) {
    const std::vector<double> truth = {u01(prior), u01(prior)};
    BayesProblem pr;
    pr.dimension = 2;
    if (conditions) {
      for (size_t b = 0; b < kStresses.size(); ++b) {
        const std::vector<double> obs = noisy_summaries(truth, stream_of(t, -1000 - static_cast<long>(b)), kStresses[b], kExponent);
        for (const std::string& n : curve_summary_names(false)) pr.summary_names.push_back(n + "@" + std::to_string(b));
        pr.summary_block.insert(pr.summary_block.end(), 2, static_cast<int>(b));
        pr.observed.insert(pr.observed.end(), obs.begin(), obs.end());
        pr.block_conditions.push_back({stress_condition(kStresses[b])});
      }
    } else {
      pr.summary_names = curve_summary_names(false);
      pr.summary_block = {0, 0};
      pr.observed = noisy_summaries(truth, stream_of(t, -1000));
    }
    const BatchSimulator sim = [t](const std::vector<RunRequest>& req) {
      std::vector<RunResult> out;
      for (const RunRequest& r : req)
        out.push_back({true, "ok",
                       r.block < 0 ? noisy_summaries(r.unit, stream_of(t, r.seed_index))
                                   : noisy_summaries(r.unit, stream_of(t, r.seed_index), kStresses[r.block], kExponent)});
      return out;
    };
    BayesOptions o;
    o.seed = 100 + t;
    o.ignore_noise = negative;
    if (student) o.noise_model = BayesOptions::NoiseModel::student_t;
    o.emulator_variance_in_likelihood = !plain;
    o.noise_varies = noise_varies;
    if (conditions) o.use_condition_defaults(kStresses.size());  // what `demcal calibrate --emulate-conditions` uses
    if (rounds >= 0) o.max_rounds = rounds;
    if (batch > 0) o.batch_runs = batch;
    o.posterior_replicates = posterior_replicates;
    const BayesResult res = bayes_calibrate(pr, sim, o);
    runs += res.runs;
    rounds_run += res.adaptive_rounds;
    bool all = true;
    for (int j = 0; j < 2; ++j) {
      std::vector<double> v;
      for (const auto& c : res.chains.chains)
        for (size_t i = 0; i < c.size(); i += 8) v.push_back(c[i][j]);  // thinned: ranks of nearly independent draws
      std::sort(v.begin(), v.end());
      auto q = [&](double p) { return v[static_cast<size_t>(p * (v.size() - 1))]; };
      const bool in90 = res.posterior[j].q05 <= truth[j] && truth[j] <= res.posterior[j].q95;
      cover90[j] += in90, all = all && in90;
      half_cover90[truth[0] >= 0.5][j] += in90;
      cover50[j] += q(0.25) <= truth[j] && truth[j] <= q(0.75);
      width[j] += (res.posterior[j].q95 - res.posterior[j].q05) / truths;
      ranks[j].push_back(static_cast<int>(std::lower_bound(v.begin(), v.end(), truth[j]) - v.begin()) * 10 / static_cast<int>(v.size() + 1));
    }
    joint90 += all;
    half_truths[truth[0] >= 0.5] += 1;
    if (conditions)
      for (size_t c = 0; c < kNewStresses.size(); ++c) {
        const ConditionPrediction pred = predict_at_conditions(res, {stress_condition(kNewStresses[c])}, 400, 500 + t);
        const std::vector<double> test = noisy_summaries(truth, stream_of(t, -2000 - static_cast<long>(c)), kNewStresses[c], kExponent);
        for (size_t k = 0; k < 2; ++k) predicted90[c][k] += pred.q05[k] <= test[k] && test[k] <= pred.q95[k];
      }
  }
  const Band b90 = binomial_band(0.9, truths), b50 = binomial_band(0.5, truths);
  bool pass = true;
  const char* names[2] = {"friction", "modulus"};
  const std::string moved =
      posterior_replicates > 0 ? " (the noise measured again on " + std::to_string(posterior_replicates) + " runs at the first posterior's median)" : "";
  std::printf("%s%s%s%s%s: %d truths, %.1f runs and %.2f adaptive rounds per calibration, %.0f s\n", negative ? "negative control (noise ignored)" : "demcal bayes",
              conditions ? " with confining stress as a control input" : heteroscedastic ? " with noise that varies over the box" : "",
              noise_varies ? " (noise model: S x g(u) over the box)" : "",
              moved.c_str(),
              student ? " (Student-t noise model)" : plain ? " (emulator variance left out of the likelihood)" : "",
              truths, static_cast<double>(runs) / truths, static_cast<double>(rounds_run) / truths,
              std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
  for (int j = 0; j < 2; ++j) {
    const double c90 = static_cast<double>(cover90[j]) / truths, c50 = static_cast<double>(cover50[j]) / truths;
    std::vector<int> bins(10, 0);
    for (int r : ranks[j]) bins[std::min(r, 9)] += 1;
    double chi2 = 0;
    for (int n : bins) chi2 += (n - truths / 10.0) * (n - truths / 10.0) / (truths / 10.0);
    const double p_uniform = gsl_cdf_chisq_Q(chi2, 9);
    const bool ok = c90 >= b90.low && c90 <= b90.high && c50 >= b50.low && c50 <= b50.high && p_uniform > 0.01;
    pass = pass && ok;
    std::printf("  %-8s 90 %% coverage %.3f (band [%.3f, %.3f]), 50 %% coverage %.3f (band [%.3f, %.3f]), rank chi2 p %.3g, "
                "mean 90 %% width %.3f of the box: %s\n",
                names[j], c90, b90.low, b90.high, c50, b50.low, b50.high, p_uniform, width[j], ok ? "pass" : "FAIL");
    std::printf("  %-8s rank histogram:", names[j]);
    for (int n : bins) std::printf(" %d", n);
    std::printf("\n");
  }
  std::printf("  joint 90 %% coverage (both at once) %.3f\n", static_cast<double>(joint90) / truths);
  for (int h = 0; h < 2; ++h)
    std::printf("  truths with friction in the %s half of the box (%d): 90 %% coverage friction %.3f, modulus %.3f\n",
                h ? "upper" : "lower", half_truths[h], static_cast<double>(half_cover90[h][0]) / std::max(1, half_truths[h]),
                static_cast<double>(half_cover90[h][1]) / std::max(1, half_truths[h]));
  if (conditions)
    for (size_t c = 0; c < kNewStresses.size(); ++c)
      for (size_t k = 0; k < 2; ++k) {
        const double cover = static_cast<double>(predicted90[c][k]) / truths;
        const bool ok = cover >= b90.low && cover <= b90.high;
        pass = pass && ok;
        std::printf("  a new test at %.0f kPa: 90 %% predictive interval of %s holds it %.3f (band [%.3f, %.3f]): %s\n",
                    kNewStresses[c] / 1e3, curve_summary_names(false)[k].c_str(), cover, b90.low, b90.high, ok ? "pass" : "FAIL");
      }
  if (report_only) {
    std::printf("report only: %s\n", pass ? "the gate would pass" : "the gate would fail");
    return 0;
  }
  if (negative) {
    std::printf("%s\n", pass ? "negative control PASSED the gate: the test has no power" : "negative control fails the gate, as it must");
    return pass ? 1 : 0;
  }
  std::printf("%s\n", pass ? "gate passed" : "gate FAILED");
  return pass ? 0 : 1;
}
