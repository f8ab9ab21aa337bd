#pragma once
// The parts of the Bayesian calibration that its files share (bayes.hpp is the method's interface):
// the packing noise and the emulators (bayes_emulators.cpp), the posterior (bayes_posterior.cpp),
// the sequential design (bayes_design.cpp); the loop that joins them is bayes.cpp.
#include <vector>

#include <Eigen/Dense>

#include "bayes.hpp"

namespace demcal::bayes_parts {

// The point an emulator over conditions reads: the parameters u, then the conditions x.
std::vector<double> with_conditions(const std::vector<double>& u, const std::vector<double>& x);
// A run whose every summary is finite.
bool usable(const RunResult& r);
// A replicate run (at the box centre or at the first posterior's median): it enters the emulators
// through its group's mean, not one by one.
bool is_replicate(const RunRequest& r);
inline constexpr const char* kPosteriorReplicateRound = "replicate at posterior";

struct Noise {
  Eigen::MatrixXd sample;    // S, block-diagonal
  Eigen::MatrixXd scale;     // the likelihood's: S x inflation
  std::vector<double> inflation, dof;  // per summary
  std::vector<std::vector<size_t>> blocks;
  std::vector<double> block_dof;
  std::vector<double> replicate_mean;
  std::vector<double> location;     // the replicates' point in [0, 1]^d (empty: the box centre)
  int count = 0;
  double sample_dof = 0;            // of S: R - 1, or pooled over blocks R - B
  std::vector<int> block_count;     // with control inputs: usable replicates per block
};
// S from the replicates, its inflation and dof; with control inputs pooled within the blocks.
Noise measure_pooled_noise(const BayesProblem& problem, const std::vector<DesignPoint>& replicates);
Noise measure_noise(const BayesProblem& problem, const std::vector<DesignPoint>& replicates, BayesOptions::NoiseModel model);
// One emulator per summary (or, with control inputs, per summary kind over (u, x)) on the usable runs.
// With a noise shape, each single-seed run's nugget is S_jj x its factor. Each replicate group enters
// as its mean at its location with its own noise of a mean: `noise`'s, and `earlier`'s when the noise
// was measured again elsewhere.
std::vector<GaussianProcess> fit_emulators(const BayesProblem& problem, const std::vector<DesignPoint>& design, const Noise& noise,
                                           const NoiseShape& shape = {}, const Noise* earlier = nullptr);
// The noise shape that the emulators' leave-one-out residuals show (bayes_noise_shape.cpp).
NoiseShape fit_noise_shape(const std::vector<GaussianProcess>& emulators, size_t dimension);

struct Posterior {
  ChainResult chains;
  std::vector<double> map;
  Eigen::MatrixXd laplace;
};
// The MAP, the Laplace covariance there, and chains started about it (rerun longer while not mixed).
Posterior sample_posterior(const EmulatedLikelihood& like, const std::vector<DesignPoint>& design, size_t d,
                           const ChainOptions& chain_options, uint64_t seed);
std::vector<double> quantiles_of(const ChainResult& c, size_t d);  // q05, q50, q95 of each parameter
// The draws of the highest posterior density holding this mass (by their log density).
std::vector<std::vector<double>> hpd_draws(const ChainResult& c, double mass);
// Per parameter: the summary and the identification verdict.
std::vector<ParameterPosterior> summarise(const Posterior& post, size_t d);

struct Pick {
  std::vector<double> unit;
  int block = -1;
};
// The next batch of runs: posterior draws far from the runs made (with control inputs each at the
// block the emulator is least sure of there).
std::vector<Pick> next_batch(const EmulatedLikelihood& like, const ChainResult& c, const std::vector<DesignPoint>& design, int batch);

}  // namespace demcal::bayes_parts
