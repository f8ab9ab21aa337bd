#pragma once
// Calibration of spec parameters against lab curves (DESIGN.md, "Calibration").
// Parameters live in a normalised space u in [0, 1]^d (linear or log scale per parameter). The
// objective sums over targets the mean squared residual of the replica-mean simulated q (and eps_v
// where the target has it) at the target's strain points, each normalised by its own scale
// (max |q_lab|, max |eps_v,lab|). Replicas use the same seeds at every evaluation (common random
// numbers), so the objective is a deterministic function of the parameters. Every simulation goes
// through the run registry: an interrupted calibration, rerun, replays its evaluations from stored
// runs and simulates only what is missing.
#include <functional>
#include <string>
#include <vector>

#include "lab_curve.hpp"
#include "registry.hpp"
#include "replication.hpp"
#include "spec.hpp"

namespace demcal {

struct Parameter {
  std::string name;  // a numeric spec key, section.key
  double lower = 0, upper = 0;
  bool log_scale = false;
};
// "name:lo:hi" or "name:lo:hi:log".
Parameter parse_parameter(const std::string& flag);
double to_unit(const Parameter& p, double x);
double from_unit(const Parameter& p, double u);

// The spec's optional [calibration] table (DESIGN.md): parameters = [{name, lower, upper, scale}],
// targets = [{file, confining_pa}] (file relative to the spec's folder), seeds, budget. Zero or empty
// where not given. SpecError names the file and key on anything unexpected.
struct CalibrationTable {
  std::vector<Parameter> parameters;
  std::vector<LabCurve> targets;
  int seeds = 0;
  long budget = 0;
};
CalibrationTable load_calibration_table(const std::string& spec_path);

struct CalibrationProblem {
  std::string spec_path;
  std::vector<Override> overrides;   // --set values, applied before the parameters
  std::vector<Parameter> parameters;
  std::vector<LabCurve> targets;
  std::vector<uint64_t> seeds;       // the replicas of every evaluation
};
// Checks names (numeric spec keys) and bounds by building the spec at both corners. SpecError on failure.
void check_problem(const CalibrationProblem& problem);

struct Evaluation {
  std::vector<double> parameters;    // physical values
  double objective = 0;
  double replica_sd = 0;             // spread of the single-replica objectives: the noise of this value
  std::string status = "ok";         // or "infeasible: <reason>" (then objective is the penalty)
  long simulated = 0, cached = 0;
  std::vector<double> residuals;     // normalised residuals of every target point (empty if infeasible)
};

constexpr double kInfeasiblePenalty = 1e3;

class Objective {
 public:
  Objective(CalibrationProblem problem, Registry& registry, int threads, std::string engine_version,
            std::function<void(const std::string&)> log = {});
  Evaluation evaluate(const std::vector<double>& physical);
  // Simulated q at each target's strain points for the last evaluated point, per target and
  // replica (for plots of the fit and its replica band).
  const std::vector<std::vector<std::vector<double>>>& last_replica_q() const { return last_replica_q_; }
  long simulations_run() const { return simulations_run_; }  // over every evaluate() so far

 private:
  CalibrationProblem problem_;
  Registry& registry_;
  int threads_;
  std::string engine_version_;
  std::function<void(const std::string&)> log_;
  long study_id_;
  std::vector<std::vector<std::vector<double>>> last_replica_q_;
  long simulations_run_ = 0;
};

struct CalibrationResult {
  std::vector<Evaluation> evaluations;  // in order, with stage names below
  std::vector<std::string> stages;      // "global" (NLopt DIRECT-L) or "local" (NLopt BOBYQA)
  size_t best = 0;
  std::string status;                   // how the optimisers stopped
};

// Global stage NLopt GN_DIRECT_L on the normalised box (deterministic, no tuning, good at the
// handful of parameters calibration has), then NLopt LN_BOBYQA from the best point. budget counts
// simulations: each evaluation costs seeds x targets of them.
CalibrationResult calibrate(Objective& objective, const CalibrationProblem& problem, long budget_simulations,
                            const std::function<void(size_t k, size_t max, const Evaluation&, const Evaluation& best)>& progress = {});

// Parameter standard errors from the Jacobian of the residual vector at the optimum:
// covariance = s^2 (J^T J)^-1 (Ceres Covariance, dense SVD), s^2 = |r|^2 / (m - p), J by central
// differences of step_unit in the normalised space (steps much smaller than that only see the
// packing's noise). This is the uncertainty of the fit given the misfit, NOT the spread from other
// packings: that one is the replica spread of the objective.
struct ParameterUncertainty {
  bool ok = false;
  std::string message;
  std::vector<double> standard_errors;             // physical units
  std::vector<std::vector<double>> correlation;    // p x p
};
ParameterUncertainty parameter_uncertainty(Objective& objective, const CalibrationProblem& problem,
                                           const std::vector<double>& best_physical, double step_unit = 0.02);

std::string evaluations_csv(const CalibrationProblem& problem, const CalibrationResult& result);
std::string best_json(const CalibrationProblem& problem, const CalibrationResult& result, long simulations,
                      const ParameterUncertainty& uncertainty);

}  // namespace demcal
