#pragma once
// `demcal calibrate --method bayes`: the Bayesian calibration of a problem already checked, its
// outputs and report (calibrate/bayes.hpp has the method).
#include <cstdint>
#include <string>
#include <vector>

#include "bayes.hpp"
#include "calibration.hpp"
#include "identification.hpp"
#include "registry.hpp"

namespace demcal {

// --pool: at most this many calibrations, their first seeds this far apart (no two share a run).
constexpr int kMaxPool = 10;
constexpr uint64_t kPoolSeedStride = 1000;

struct BayesCommandOptions {
  int replicates = 20, initial_runs = 0, predictive_runs = 10;
  int posterior_replicates = 0;  // runs at the first posterior's median that measure the noise again there (BayesOptions)
  int rounds = -1, batch_runs = -1;  // -1: the method's defaults (3 rounds of 5; with conditions, 6 of 2 per target)
  // --batch workers: the runs the threads or MPI workers make at once; a round is then at least this
  // large, so that none waits. 0: the batch is batch_runs or the method's default, whatever the
  // worker count (so that the results do not depend on it).
  int workers = 0;
  long max_runs = 0;  // requests (each runs every target, or one with conditions); 0: the rounds limit only
  bool emulate_conditions = false;  // control inputs: each run one target at its own conditions (bayes_dem.hpp)
  uint64_t first_seed = 1001;
  int pool = 1;  // independent calibrations pooled as a mixture (calibrate_bayes_pooled)
  Parallelism parallelism;
  std::string out_dir, command;
  std::string target_states_md;  // report.md's section on targets run at their own state, or empty
};

// The method's options from the command's, checked against the problem (SpecError naming the flag).
BayesOptions bayes_options(const CalibrationProblem& problem, const BayesCommandOptions& options);
// Returns the exit status; SpecError for options that cannot work.
// verdicts, when given: each parameter's (for a pooled calibration to count, never read back from text).
int calibrate_bayes(const CalibrationProblem& problem, Registry& registry, const BayesCommandOptions& options,
                    std::vector<Verdict>* verdicts = nullptr);
// options.pool calibrations, each with its own first seed (1000 apart) in OUT/calibration_k, their
// posteriors pooled as an equal mixture in OUT (posterior_samples.csv, posterior_summary.csv,
// report.md): the interval then carries the variance of the calibration's own draw.
int calibrate_bayes_pooled(const CalibrationProblem& problem, Registry& registry, const BayesCommandOptions& options);

}  // namespace demcal
