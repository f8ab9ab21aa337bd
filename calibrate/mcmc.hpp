#pragma once
// Markov chain Monte Carlo on a log density over a box: several random-walk Metropolis-Hastings
// chains (OpenTURNS RandomWalkMetropolisHastings), each a pilot that tunes the proposal's scale
// then a main run from the pilot's last state with the pilots' pooled covariance times 2.38^2 / d,
// and the convergence diagnostics of Vehtari et al. (2021): rank-normalised split R-hat (the larger
// of bulk and folded) and bulk effective sample size.
#include <cstdint>
#include <functional>
#include <vector>

#include <Eigen/Dense>

namespace demcal {

using LogDensity = std::function<double(const std::vector<double>&)>;

struct ChainOptions {
  int chains = 4;
  int pilot = 1000;   // steps per chain to tune the proposal (discarded: the burn-in)
  int draws = 2000;   // kept per chain
  uint64_t seed = 1;  // OpenTURNS' generator is seeded per chain from this
};

struct ChainResult {
  std::vector<std::vector<std::vector<double>>> chains;  // [chain][draw][parameter]
  std::vector<std::vector<double>> log_density;           // [chain][draw]
  std::vector<double> rhat, ess;                          // per parameter
  std::vector<double> acceptance;                         // per chain, main run
};

// starts: one point per chain, inside [lower, upper]; proposal_covariance: the first pilot's.
ChainResult sample_chains(const LogDensity& log_density, const std::vector<std::vector<double>>& starts,
                          const Eigen::MatrixXd& proposal_covariance, const std::vector<double>& lower,
                          const std::vector<double>& upper, const ChainOptions& options);

// Diagnostics of one parameter, draws[chain][iteration] (equal lengths, at least 4 each).
double rank_normalised_rhat(const std::vector<std::vector<double>>& draws);
double bulk_ess(const std::vector<std::vector<double>>& draws);

}  // namespace demcal
