#pragma once
// Bayesian calibration of an expensive, noisy simulator: calibrate-emulate-sample (BAYES.md 4).
//  1. Replicates: R runs at the centre of the normalised box, one seed each, measure the packing
//     noise: the sample covariance S of the summaries within each block (one block per target; runs
//     of different targets are independent). S is itself uncertain (BAYES.md 1.6 measured the
//     undercoverage of plugging it in): integrated out under a Jeffreys prior, the lab's summaries of
//     a block of p_b follow a multivariate Student t with R - p_b degrees of freedom and scale
//     S (R - 1) / (R - p_b); or, as BAYES.md's stand-in did and the default here, a normal with S
//     inflated by (R - 1) / (R - p_b - 2) (the inverse-Wishart mean). The Student t, with the
//     emulator variance on top, over-covers the stand-in (90 % intervals cover 0.965 and 0.945 of
//     200 truths, outside the binomial band); the inflated normal covers 0.930 and 0.935, inside it
//     (docs/validation/calibration-coverage.md). With posterior_replicates, R' more runs at the first
//     posterior's median (after the initial design) measure S again where the likelihood reads it
//     (BAYES.md 4.2), for a noise that changes over the box; the centre's replicates then only place
//     that first posterior.
//  2. Design: a maximin Latin hypercube of about 10 runs per parameter, a fresh seed each.
//  3. Emulators: one Gaussian process per summary (emulator.hpp) with the noise S_jj as each
//     single-seed run's nugget (S_jj / R for the replicates' mean).
//  4. Likelihood: per block, s_obs ~ N(m(u), S' / target_replicas + diag v(u)) (or the Student t
//     of that scale), m and v the emulators' mean and variance, S' the inflated S; prior uniform on
//     the box (log-uniform for log-scale parameters).
//  5. Posterior: MAP by NLopt on the emulated posterior, a Laplace covariance there, then MCMC
//     (mcmc.hpp) from the MAP.
//  With control inputs (BayesProblem::block_conditions, Kennedy and O'Hagan's eta(x, theta)) every
//  block is one test at its own conditions x_b (confining stress, void ratio) with the same
//  summaries, and each run simulates one block: the replicates go round the blocks at the box's
//  centre and S is pooled within them (each block about its own mean, R - B degrees of freedom,
//  inflated by nu / (nu - p_b - 1)); the design is a maximin Latin hypercube over the parameters
//  and a block index, about 10 runs per parameter and condition; one emulator per summary spans
//  (theta, x); the likelihood takes the emulators' joint covariance over the blocks (one theta,
//  several x: their errors are shared), and a sequential run goes to the block whose summaries the
//  emulator is least sure of at that draw. Only the inflated normal is offered there.
//  6. Sequential design: batches of runs at the posterior draws with the most
//     posterior density x sum_j v_j / S_jj, at least a quarter of the posterior's 90 % width apart
//     and from earlier runs (at most 0.05 of the box: BAYES.md's fixed 0.08 stalls on a narrow
//     posterior, and a wide one finds no room between the design's points), until the
//     5/50/95 % quantiles move less than a tenth of the 90 % width and the emulator variance over the
//     90 % highest-density draws is below a tenth of the noise, or the rounds or runs run out.
// The simulator is a callback, so the DEM (bayes_dem.hpp) and analytic stand-ins (the coverage tests)
// run through this same code. Everything is deterministic in the options' seed.
#include <cmath>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "identification.hpp"
#include "emulator.hpp"
#include "mcmc.hpp"

namespace demcal {

struct DesignPoint;

// How the packing noise changes over the box (BayesOptions::noise_varies): the noise covariance at
// u is S x factor(u), S the replicates' at the centre. An empty slope: S everywhere.
struct NoiseShape {
  std::vector<double> slope;  // per parameter, of log factor in the normalised space
  double factor(const std::vector<double>& u) const {
    double eta = 0;
    for (size_t k = 0; k < slope.size(); ++k) eta += slope[k] * (u[k] - 0.5);
    return std::exp(eta);
  }
};

struct BayesOptions {
  int replicates = 20;         // runs at the box centre: the packing noise
  int initial_runs = 0;        // maximin LHS size; 0: 10 per parameter
  int batch_runs = 5;          // per adaptive round
  int max_rounds = 3;          // adaptive rounds at most
  long max_runs = 0;           // simulator runs at most, replicates included (0: only the rounds limit)
  double target_replicas = 1;  // the observed curve is the mean curve of this many specimens
  // Per summary, what a mean curve of target_replicas runs gives less what one run gives
  // (mean_curve_offset), from the usable replicate runs; the likelihood compares the observed with
  // the emulated mean plus it. Unset: zero, the observed summaries are taken as the mean of the
  // specimens' own (the analytic stand-ins).
  std::function<std::vector<double>(const std::vector<DesignPoint>& replicates)> mean_curve_offset;
  // How the noise covariance's own uncertainty enters the likelihood (step 1 above).
  enum class NoiseModel { student_t, inflated_normal };
  NoiseModel noise_model = NoiseModel::inflated_normal;
  // The emulator's variance widens the likelihood (the conservative choice, BAYES.md 4.4); off, it
  // only places the sequential runs (as approxposterior does). For the coverage study.
  bool emulator_variance_in_likelihood = true;
  // The noise as S x g(u) with log g linear over the box, its slope fit each round to the design
  // runs' leave-one-out residuals (bayes_noise_shape.cpp); off, S holds everywhere. Without control
  // inputs only.
  bool noise_varies = false;
  // Runs at the first posterior's median (after the initial design) that measure the noise again
  // there, where the likelihood reads it: S, its inflation and the mean-curve offset are then these
  // runs', and the box centre's replicates only place the first posterior. 0: S stays the centre's.
  // Without control inputs only.
  int posterior_replicates = 0;
  ChainOptions chains;
  uint64_t seed = 1;           // design and chains
  // Negative control for the coverage tests only: the packing noise is left out of the likelihood
  // (what a least-squares fit that treats the objective as smooth does).
  bool ignore_noise = false;
  // condition_blocks: the blocks of a problem with control inputs (0: none), condition_inputs its
  // conditions' count.
  bool IsValid(size_t parameters, size_t summaries_per_block, std::string* error, size_t condition_blocks = 0,
               size_t condition_inputs = 0) const;
  // With control inputs each run informs one block, so the sequential design takes more, smaller
  // steps: 6 rounds of 2 runs per block (the stand-in's intervals over-cover at the 50 % level
  // with 3 rounds of 5, and cover at both levels with these; docs/validation/calibration-over-conditions.md).
  void use_condition_defaults(size_t blocks) {
    max_rounds = 6;
    batch_runs = static_cast<int>(2 * blocks);
  }
  // The initial design's size: initial_runs, or 10 per emulator input (parameters and conditions).
  int initial_design_runs(size_t emulator_inputs) const { return initial_runs ? initial_runs : static_cast<int>(10 * emulator_inputs); }
};

struct BayesProblem {
  size_t dimension = 0;                    // parameters, in [0, 1]^d
  std::vector<std::string> summary_names;  // p
  std::vector<int> summary_block;          // p: the block (target) of each summary
  std::vector<double> observed;            // p
  // Per summary (or empty): the smallest noise variance to use, for a summary that can come out the
  // same in every replicate (a broken-bond fraction of zero); 0: a zero variance is an error.
  std::vector<double> noise_floor_variance;
  // Control inputs: per block its conditions in [0, 1]^c; every block then has the same summaries in
  // the same order (summary j is kind j % p_b of block j / p_b) and each run simulates one block.
  // Empty: every run simulates every block.
  std::vector<std::vector<double>> block_conditions;
  bool has_conditions() const { return !block_conditions.empty(); }
};

struct RunRequest {
  std::vector<double> unit;
  long seed_index = 0;  // distinct per run: the simulator maps it to a seed
  std::string round;    // "replicate", "initial", "replicate at posterior", "adaptive 1", ...
  int block = -1;       // with control inputs, the one block (test) this run simulates; -1: every block
};
struct RunResult {
  bool ok = false;
  std::string status;             // "ok", or why it failed (failed runs are kept and left out of fits)
  std::vector<double> summaries;  // p, or with RunRequest::block the block's p_b
};
// Runs a batch (in parallel if it can); results in request order.
using BatchSimulator = std::function<std::vector<RunResult>(const std::vector<RunRequest>&)>;

struct DesignPoint {
  RunRequest request;
  RunResult result;
};

// Why the calibrate-emulate-sample loop stopped (BAYES.md step 6).
enum class BayesStop { none, converged, round_limit, run_budget, no_candidates };

struct ParameterPosterior {  // in the normalised space
  double mean = 0, sd = 0, q05 = 0, q50 = 0, q95 = 0, rhat = 0, ess = 0, map = 0, laplace_sd = 0;
  Identification identification;
};

// The emulated likelihood: what MCMC samples and what the outputs report per draw.
class EmulatedLikelihood {
 public:
  EmulatedLikelihood() = default;
  // noise_scale: the likelihood's covariance (normal) or scale matrix (Student t), block-diagonal;
  // blocks[b]: the summaries of block b, dof[b] its degrees of freedom (0: normal).
  // With block_conditions (control inputs), one emulator per summary kind over (u, x_b), dof all 0.
  EmulatedLikelihood(std::vector<GaussianProcess> emulators, Eigen::MatrixXd noise_scale,
                     std::vector<std::vector<size_t>> blocks, std::vector<double> dof,
                     std::vector<double> nugget_variance, std::vector<double> observed,
                     std::vector<std::vector<double>> block_conditions = {}, NoiseShape noise_shape = {});
  struct Terms {
    double log_likelihood = 0;
    double variance_ratio = 0;  // sum_j v_j(u) / S_jj: how much the emulator is unsure here
    double chi2 = 0;            // squared Mahalanobis distance of observed from the emulated mean
    double fit_p = 1;           // the chance of a distance at least this large (Bonferroni over blocks)
    std::vector<double> mean, variance;
    std::vector<double> block_variance_ratio;  // with control inputs, variance_ratio per block
  };
  Terms at(const std::vector<double>& u) const;
  double log_density(const std::vector<double>& u) const;  // log likelihood inside the box, -inf outside
  // The emulated mean of every summary (p) at u.
  std::vector<double> means(const std::vector<double>& u) const;
  const std::vector<GaussianProcess>& emulators() const { return emulators_; }
  const std::vector<std::vector<double>>& block_conditions() const { return conditions_; }
  void set_emulator_variance(bool on) { emulator_variance_ = on; }
  const NoiseShape& noise_shape() const { return noise_shape_; }

 private:
  // Two summaries' emulators err together: one run's noise enters both through their kriging
  // weights. Per pair of summaries, their noise correlation times sqrt(nugget_i nugget_j) per run.
  struct SharedNoise {
    size_t i = 0, j = 0;
    Eigen::VectorXd per_run;
  };
  bool emulator_variance_ = true;
  std::vector<SharedNoise> shared_noise_;
  std::vector<GaussianProcess> emulators_;
  Eigen::MatrixXd noise_;
  std::vector<std::vector<size_t>> blocks_;
  std::vector<double> dof_;
  std::vector<double> nugget_, observed_;
  std::vector<std::vector<double>> conditions_;
  NoiseShape noise_shape_;
  Terms at_conditions(const std::vector<double>& u) const;
};

struct BayesResult {
  std::vector<DesignPoint> design;              // every run, in order, failed ones too
  std::vector<std::vector<double>> noise_covariance;  // p x p: S, the replicates' sample covariance, block-diagonal
  std::vector<double> inflation;                 // per summary: likelihood scale over the sample covariance S
  std::vector<double> dof;                       // per summary: its block's Student-t degrees of freedom (0: normal)
  int replicates_ok = 0;
  std::vector<double> mean_curve_offset;         // per summary (BayesOptions::mean_curve_offset), or empty
  EmulatedLikelihood likelihood;
  ChainResult chains;                            // normalised space
  std::vector<double> map;                       // normalised space
  std::vector<ParameterPosterior> posterior;
  std::vector<std::vector<double>> quantile_history;  // per fit: q05, q50, q95 of each parameter
  int adaptive_rounds = 0;
  BayesStop stop = BayesStop::none;              // why the loop stopped (step 6)
  std::string stop_reason;                       // the same, with its numbers
  bool converged = false;                        // stop == BayesStop::converged
  double last_shift = 0;                         // largest quantile move in the last round, in 90 % widths
  long runs = 0;                                 // simulator runs made (failed ones included)
  double loo_fraction_within_3 = 0;              // of standardised leave-one-out residuals, all emulators
  double max_variance_ratio_hpd = 0;             // over the 90 % highest-density draws
  double map_chi2 = 0, map_chi2_p = 1;           // at the MAP: distance and its p-value (Terms::fit_p)
  bool model_error = false;                      // map_chi2_p < kModelErrorP
};
constexpr double kModelErrorP = 1e-3;
// Past these (last round's quantile move in 90 % widths; emulator variance over the noise in the
// 90 % HPD), a calibration stopped by its round or run limit reports every parameter "not converged".
constexpr double kUnsettledShift = 0.5;
constexpr double kUnsettledVariance = 1.0;
// A parameter whose 90 % posterior interval spans more than half its box (in the normalised space)
// is reported "not identified", as the least-squares path does with its 95 % interval.
constexpr double kUnidentifiedWidth = 0.5;

BayesResult bayes_calibrate(const BayesProblem& problem, const BatchSimulator& simulate, const BayesOptions& options,
                            const std::function<void(const std::string&)>& log = {});

// With control inputs: the posterior predictive of a new test's summaries (one run, one specimen)
// at conditions x in [0, 1]^c: at `draws` posterior draws picked evenly through the chains, the
// emulated mean plus a normal of the emulator's variance and the packing noise's (the pooled S
// times its inflation). Per summary kind: the 5, 50 and 95 % quantiles. Deterministic in seed.
struct ConditionPrediction {
  std::vector<double> q05, q50, q95;
};
ConditionPrediction predict_at_conditions(const BayesResult& result, const std::vector<double>& x, int draws, uint64_t seed);
// The same from the emulators (one per summary kind), each kind's noise variance and draws (normalised).
ConditionPrediction emulated_prediction(const std::vector<GaussianProcess>& emulators, const std::vector<double>& noise_variance,
                                        const std::vector<std::vector<double>>& draws, const std::vector<double>& x, uint64_t seed);

// Sets converged from the stop and, when a round or run limit stopped a posterior that was
// still moving or resting where the emulator is unsure (kUnsettledShift, kUnsettledVariance), marks
// every parameter "not converged: ..." in place of "identified".
void mark_unsettled(BayesResult& result);

// The q-quantile of a sample by linear interpolation between order statistics; NaN when empty.
double sample_quantile(std::vector<double> values, double q);

// Maximin Latin hypercube of n points in [0, 1]^d (OpenTURNS MonteCarloLHS, best minimum distance of 1000).
std::vector<std::vector<double>> maximin_lhs(size_t n, size_t d, uint64_t seed);

}  // namespace demcal
