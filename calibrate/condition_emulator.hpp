#pragma once
// The emulators of a calibration over conditions (`--emulate-conditions`), kept beside its posterior
// as emulators.json, so that `demcal predict` reads a new test's summaries at its own confining
// stress and state from them, with DEM runs as a check rather than as the prediction: each GP's
// design points, values, nuggets and hyperparameters (rebuilt bit for bit), the conditions' ranges
// and scales, the pooled noise, and posterior draws in the normalised box.
#include <cstdint>
#include <string>
#include <vector>

#include "bayes.hpp"
#include "bayes_dem.hpp"
#include "lab_curve.hpp"
#include "problem.hpp"

namespace demcal {

struct ConditionEmulator {
  std::string path;                        // the file read, or empty
  TargetConditions conditions;             // names, ranges and scales (unit: the calibration's targets)
  std::vector<Parameter> parameters;       // as calibrated (the box the draws are normalised over)
  std::vector<std::string> summaries;      // summary kinds, one emulator each (lab_summary_names)
  std::vector<GaussianProcess> emulators;  // over (normalised parameters, normalised conditions)
  std::vector<double> noise_variance;      // per kind: one specimen's packing noise (pooled S times its inflation)
  std::vector<std::vector<double>> draws;  // posterior draws, normalised, picked evenly through the chains
};

// From a finished calibration over conditions; std::invalid_argument when it has none.
ConditionEmulator condition_emulator(const CalibrationProblem& problem, const BayesResult& result, int draws);
std::string condition_emulator_json(const ConditionEmulator& emulator);
// emulators.json in a calibration folder, or the file itself. SpecError naming the file and what is
// wrong or missing. A folder without one gives an emulator with no summaries.
ConditionEmulator read_condition_emulator(const std::string& folder_or_file);
std::string condition_emulator_path(const std::string& folder_or_file);

// A target's conditions in [0, 1]^c (outside where the target lies outside the calibrated range).
// SpecError naming the target when it lacks the state the emulators take, or its summaries differ.
std::vector<double> target_unit_conditions(const ConditionEmulator& emulator, const LabCurve& target);

// The posterior predictive of one specimen's summaries at x (ConditionPrediction: 5, 50, 95 %).
ConditionPrediction predict_conditions(const ConditionEmulator& emulator, const std::vector<double>& x, uint64_t seed);

// Per target of `demcal predict`: the emulators' predictive interval of each summary beside the lab's
// value, and how many of the DEM check runs at posterior draws fall inside it.
struct EmulatedSummary {
  std::string name;       // the summary kind
  double lab = 0, q05 = 0, q50 = 0, q95 = 0;
  int dem_runs = 0, dem_inside = 0;  // usable DEM runs, and of them inside [q05, q95]
};
struct EmulatedTarget {
  std::vector<double> conditions;  // physical, in the emulator's order
  bool extrapolated = false;       // outside the calibrated range of some condition
  std::vector<EmulatedSummary> summaries;
};
// dem_summaries: per DEM run, every target's summaries one target after another (RunResult::summaries);
// NaN entries (a failed run) are not counted. Deterministic in seed.
std::vector<EmulatedTarget> emulated_targets(const ConditionEmulator& emulator, const std::vector<LabCurve>& targets,
                                             const std::vector<std::vector<double>>& dem_summaries, uint64_t seed);
std::string emulated_csv(const ConditionEmulator& emulator, const std::vector<LabCurve>& targets,
                         const std::vector<EmulatedTarget>& emulated);

}  // namespace demcal
