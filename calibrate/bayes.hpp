#pragma once
// Bayesian calibration of an expensive, noisy simulator: calibrate-emulate-sample (BAYES.md 4).
//  1. Replicates: R runs at the centre of the normalised box, one seed each, measure the packing
//     noise: the sample covariance S of the summaries within each block (one block per target; runs
//     of different targets are independent), inflated by (R - 1) / (R - p_b - 2) so that its inverse
//     is unbiased (the inverse-Wishart mean; BAYES.md 1.6 measured the need).
//  2. Design: a maximin Latin hypercube of about 10 runs per parameter, a fresh seed each.
//  3. Emulators: one Gaussian process per summary (emulator.hpp) with the noise S_jj as each
//     single-seed run's nugget (S_jj / R for the replicates' mean).
//  4. Likelihood: s_obs ~ N(m(u), S / target_replicas + diag v(u)), m and v the emulators' mean and
//     variance; prior uniform on the box (log-uniform for log-scale parameters).
//  5. Posterior: MAP by NLopt on the emulated posterior, a Laplace covariance there, then MCMC
//     (mcmc.hpp) from the MAP.
//  6. Sequential design: batches of runs at the posterior draws with the most
//     posterior density x sum_j v_j / S_jj, at least 0.08 apart and from earlier runs, until the
//     5/50/95 % quantiles move less than a tenth of the 90 % width and the emulator variance over the
//     90 % highest-density draws is below a tenth of the noise, or the rounds or runs run out.
// The simulator is a callback, so the DEM (bayes_dem.hpp) and analytic stand-ins (the coverage tests)
// run through this same code. Everything is deterministic in the options' seed.
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "emulator.hpp"
#include "mcmc.hpp"

namespace demcal {

struct BayesOptions {
  int replicates = 20;         // runs at the box centre: the packing noise
  int initial_runs = 0;        // maximin LHS size; 0: 10 per parameter
  int batch_runs = 5;          // per adaptive round
  int max_rounds = 3;          // adaptive rounds at most
  long max_runs = 0;           // simulator runs at most, replicates included (0: only the rounds limit)
  double target_replicas = 1;  // the observed summaries are the mean of this many specimens
  ChainOptions chains;
  uint64_t seed = 1;           // design and chains
  // Negative control for the coverage tests only: the packing noise is left out of the likelihood
  // (what a least-squares fit that treats the objective as smooth does).
  bool ignore_noise = false;
  bool IsValid(size_t parameters, size_t summaries_per_block, std::string* error) const;
};

struct BayesProblem {
  size_t dimension = 0;                    // parameters, in [0, 1]^d
  std::vector<std::string> summary_names;  // p
  std::vector<int> summary_block;          // p: the block (target) of each summary
  std::vector<double> observed;            // p
};

struct RunRequest {
  std::vector<double> unit;
  long seed_index = 0;  // distinct per run: the simulator maps it to a seed
  std::string round;    // "replicate", "initial", "adaptive 1", ...
};
struct RunResult {
  bool ok = false;
  std::string status;             // "ok", or why it failed (failed runs are kept and left out of fits)
  std::vector<double> summaries;  // p
};
// Runs a batch (in parallel if it can); results in request order.
using BatchSimulator = std::function<std::vector<RunResult>(const std::vector<RunRequest>&)>;

struct DesignPoint {
  RunRequest request;
  RunResult result;
};

struct ParameterPosterior {  // in the normalised space
  double mean = 0, sd = 0, q05 = 0, q50 = 0, q95 = 0, rhat = 0, ess = 0, map = 0, laplace_sd = 0;
  std::string identification;  // "identified", or "not identified: ..." and other findings
};

// The emulated likelihood: what MCMC samples and what the outputs report per draw.
class EmulatedLikelihood {
 public:
  EmulatedLikelihood() = default;
  EmulatedLikelihood(std::vector<GaussianProcess> emulators, Eigen::MatrixXd noise_covariance,
                     std::vector<double> nugget_variance, std::vector<double> observed);
  struct Terms {
    double log_likelihood = 0;
    double variance_ratio = 0;  // sum_j v_j(u) / S_jj: how much the emulator is unsure here
    double chi2 = 0;            // the Mahalanobis distance of observed from the emulated mean
    std::vector<double> mean, variance;
  };
  Terms at(const std::vector<double>& u) const;
  double log_density(const std::vector<double>& u) const;  // log likelihood inside the box, -inf outside
  const std::vector<GaussianProcess>& emulators() const { return emulators_; }

 private:
  std::vector<GaussianProcess> emulators_;
  Eigen::MatrixXd noise_;
  std::vector<double> nugget_, observed_;
};

struct BayesResult {
  std::vector<DesignPoint> design;              // every run, in order, failed ones too
  std::vector<std::vector<double>> noise_covariance;  // p x p, inflated, block-diagonal
  std::vector<double> inflation;                 // per summary (its block's factor)
  int replicates_ok = 0;
  EmulatedLikelihood likelihood;
  ChainResult chains;                            // normalised space
  std::vector<double> map;                       // normalised space
  std::vector<ParameterPosterior> posterior;
  std::vector<std::vector<double>> quantile_history;  // per fit: q05, q50, q95 of each parameter
  int adaptive_rounds = 0;
  std::string stop_reason;
  long runs = 0;                                 // simulator runs made (failed ones included)
  double loo_fraction_within_3 = 0;              // of standardised leave-one-out residuals, all emulators
  double max_variance_ratio_hpd = 0;             // over the 90 % highest-density draws
  double map_chi2 = 0, map_chi2_p = 1;           // at the MAP, on p degrees of freedom
  bool model_error = false;                      // map_chi2_p < kModelErrorP
};
constexpr double kModelErrorP = 1e-3;

BayesResult bayes_calibrate(const BayesProblem& problem, const BatchSimulator& simulate, const BayesOptions& options,
                            const std::function<void(const std::string&)>& log = {});

// Maximin Latin hypercube of n points in [0, 1]^d (OpenTURNS MonteCarloLHS, best minimum distance of 1000).
std::vector<std::vector<double>> maximin_lhs(size_t n, size_t d, uint64_t seed);

}  // namespace demcal
