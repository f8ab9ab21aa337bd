#pragma once
// The DEM as the simulator of a Bayesian calibration: each request runs every target's spec (or,
// with control inputs, the one target RunRequest::block names) at the
// request's parameters with its own seed (first_seed + index x targets + target: different targets
// are different specimens), through run_replicas, so that every run is a registry row and a rerun
// simulates only what is missing. Summaries (summaries.hpp) of each target's curve read at the lab's
// strain points; the lab's own summaries are the observations.
#include <functional>
#include <map>
#include <string>
#include <vector>

#include "bayes.hpp"
#include "workers.hpp"
#include "problem.hpp"
#include "registry.hpp"

namespace demcal {

// The summaries of every target (names, blocks, the lab's own values as the observations); SpecError
// naming the file when a lab curve has no positive peak to summarise.
// With conditions, the targets' conditions (target_conditions) become the blocks' control inputs.
BayesProblem bayes_problem(const CalibrationProblem& problem, bool conditions = false);
// A target's summary names: a triaxial curve's, or a direct shear curve's.
std::vector<std::string> lab_summary_names(const LabCurve& lab);

// Control inputs for a calibration over a material's conditions (bayes.hpp, block_conditions): the
// confining stress (log scale) and, when every target carries its own void ratio (or every one its
// relative density), that state, each normalised over the targets' own range; an input that does not
// vary is left out. SpecError when nothing varies, or the targets' summaries differ (one curve with
// eps_v, one without; a shear box beside a triaxial test).
struct TargetConditions {
  std::vector<std::string> names;          // "confining_pa" (log), "void_ratio" or "relative_density"
  std::vector<double> lower, upper;        // physical range over the targets
  std::vector<bool> log_scale;
  std::vector<std::vector<double>> unit;   // per target, in [0, 1]^c
  // x in [0, 1]^c for physical values (one per name); outside [0, 1] when outside the targets' range.
  std::vector<double> to_unit(const std::vector<double>& physical) const;
};
TargetConditions target_conditions(const CalibrationProblem& problem);
// A target's value of one condition ("confining_pa", "void_ratio" or "relative_density").
double target_condition_value(const std::string& name, const LabCurve& target);
// The report's paragraph on them.
std::string target_conditions_markdown(const TargetConditions& conditions, size_t targets);

class DemSimulator {
 public:
  // study_kind names the registry study that holds the runs ("calibration"; `demcal predict`: "prediction").
  DemSimulator(CalibrationProblem problem, uint64_t first_seed, Registry& registry, Parallelism parallelism, std::string physics_id,
               const std::string& study_kind = "calibration");
  std::vector<RunResult> operator()(const std::vector<RunRequest>& requests);
  // The same at physical parameter values, one point per request (their unit coordinates unused):
  // `demcal predict` runs posterior draws read from a CSV, which need not round-trip through the box.
  std::vector<RunResult> run_at(const std::vector<RunRequest>& requests, const std::vector<std::vector<double>>& points);

  struct RunCurves {                            // per target, at the lab strains
    std::vector<std::vector<double>> q_pa, ev;
    std::vector<std::string> keys;              // registry keys
    std::vector<uint64_t> seeds;
  };
  // Every request's curves, by seed index (the design, and predictive runs).
  const std::map<long, RunCurves>& curves() const { return curves_; }
  long study_id() const { return study_id_; }
  long simulations_run() const { return simulated_; }
  long simulations_cached() const { return cached_; }
  const CalibrationProblem& problem() const { return problem_; }
  std::vector<double> physical(const std::vector<double>& unit) const;
  // Progress of each batch (runs done, of, seconds left); empty: none.
  void set_progress(std::function<void(size_t, size_t, double)> progress) { progress_ = std::move(progress); }

 private:
  CalibrationProblem problem_;
  uint64_t first_seed_;
  Registry& registry_;
  Parallelism parallelism_;
  std::string physics_id_;
  long study_id_ = 0;
  std::map<long, RunCurves> curves_;
  long simulated_ = 0, cached_ = 0;
  std::function<void(size_t, size_t, double)> progress_;
};

}  // namespace demcal
