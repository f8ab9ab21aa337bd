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
// targets = [{file, confining_pa}] (file relative to the spec's folder), method, seeds (least
// squares), replicates (bayes), budget. Zero or empty
// where not given. SpecError names the file and key on anything unexpected.
struct CalibrationTable {
  std::vector<Parameter> parameters;
  std::vector<LabCurve> targets;
  int seeds = 0;
  long budget = 0;
  double target_replicas = 0;  // 0: not given
  std::string method;          // "bayes", "least-squares", or empty: not given
  int replicates = 0;
};
CalibrationTable load_calibration_table(const std::string& spec_path);
// One line per [calibration] key, for `demcal keys`.
std::string describe_calibration_keys();

struct CalibrationProblem {
  std::string spec_path;
  std::vector<Override> overrides;   // --set values, applied before the parameters
  std::vector<Parameter> parameters;
  std::vector<LabCurve> targets;
  std::vector<uint64_t> seeds;       // the replicas of every evaluation
  // How many independent specimens (or DEM runs) each target curve is the mean of: its own packing
  // noise is the replicas' spread / sqrt(target_replicas). 1 for a single lab test.
  double target_replicas = 1;
};
// The overrides that make one target's spec at physical parameter values x: --set values, the
// parameters, the target's confining stress, and shearing a little past its last strain.
std::vector<Override> target_overrides(const CalibrationProblem& problem, const std::vector<double>& x, const LabCurve& target);
// Linear interpolation of a curve column (kCurveColumns) at each strain; the last value past the end.
double at_strain(const std::vector<CurveRow>& curve, int column, double eps);
std::vector<double> curve_at_strains(const std::vector<CurveRow>& curve, int column, const std::vector<double>& strains);

// The text that names a problem's study (spec, overrides, parameters, every target point); each
// method adds what else changes its runs (seeds).
std::string problem_identity(const CalibrationProblem& problem);

// Checks names (numeric spec keys) and bounds by building the spec at both corners. SpecError on failure.
void check_problem(const CalibrationProblem& problem);

struct Evaluation {
  std::vector<double> parameters;    // physical values
  double objective = 0;
  double replica_sd = 0;             // spread of the single-replica objectives: the noise of this value
  bool feasible = true;              // false: a run failed; the objective is then the penalty
  std::string infeasible_reason;     // the failed run's outcome text
  std::string status_text() const { return feasible ? "ok" : "infeasible: " + infeasible_reason; }  // as stored
  long simulated = 0, cached = 0;
  std::vector<double> residuals;     // normalised, weighted so that their squares sum to the objective (empty if infeasible)
  std::vector<std::vector<double>> replica_residuals;  // the same, of each replica's own curve
};

constexpr double kInfeasiblePenalty = 1e3;
// Finite-difference step in the normalised space, for the local stage and the uncertainty: DEM
// curves are rough at small steps, and a step much below this differentiates packing noise.
constexpr double kJacobianStep = 0.05;

class Objective {
 public:
  Objective(CalibrationProblem problem, Registry& registry, int threads, std::string physics_id,
            std::function<void(const std::string&)> log = {});
  Evaluation evaluate(const std::vector<double>& physical);
  // Simulated q at each target's strain points for the last evaluated point, per target and
  // replica (for plots of the fit and its replica band).
  const std::vector<std::vector<std::vector<double>>>& last_replica_q() const { return last_replica_q_; }
  const std::vector<std::vector<std::vector<double>>>& last_replica_ev() const { return last_replica_ev_; }
  long simulations_run() const { return simulations_run_; }  // over every evaluate() so far
  // While a stage is set, every evaluate() is also an `evaluations` row of this calibration's study
  // (numbered in order); the study is named by the spec and a hash of the whole problem, and its
  // rows are cleared when an Objective for it is made.
  void set_stage(std::string stage) { stage_ = std::move(stage); }
  long study_id() const { return study_id_; }

 private:
  void record(const Evaluation& e);
  CalibrationProblem problem_;
  Registry& registry_;
  int threads_;
  std::string physics_id_;
  std::function<void(const std::string&)> log_;
  long study_id_;
  std::vector<std::vector<std::vector<double>>> last_replica_q_, last_replica_ev_;
  long simulations_run_ = 0;
  std::string stage_;
  long recorded_ = 0;
};

// The least-squares method's tuning, with the defaults it was measured with (Ceres' Solver::Options
// is the model). IsValid explains the first bad value.
struct LeastSquaresOptions {
  double global_share = 0.25;           // of the evaluations, for the maximin design (at least 2d + 1 points)
  double jacobian_step = kJacobianStep; // forward-difference step in the normalised box
  double initial_trust_region = 0.2;    // Ceres dogleg radius in the normalised box
  double max_trust_region = 0.5;
  int max_local_iterations = 100;
  double parameter_tolerance = 1e-3;
  double noise_stop_fraction = 0.1;     // stop when an iteration gains less than this share of the replica noise
  bool IsValid(std::string* error) const;
};

// Why the local stage ended (Ceres' TerminationType is the model).
enum class LocalStop {
  converged,           // Ceres converged
  noise_floor,         // an iteration gained less than the objective's replica noise allows to see
  below_jacobian_step, // the trust region shrank below the finite-difference step
  budget,              // the simulation budget ran out
  solver_stopped,      // Ceres stopped otherwise (its message in local_stop)
  skipped_infeasible,  // every point of the global stage failed
  skipped_budget,      // no budget left after the global stage
};
const char* to_string(LocalStop stop);

struct CalibrationResult {
  std::vector<Evaluation> evaluations;  // in order, with stage names below
  std::vector<std::string> stages;      // "global" (maximin design) or "local" (Ceres trust-region dogleg)
  size_t best = 0;                      // the estimate: the local stage's final point, else the global stage's best
  std::string status;                   // how the optimisers stopped
  // The local stage reached a minimum as far as the packing noise lets it see one (converged, or
  // stopped by the noise); false when the budget or a failed evaluation stopped it, or it was skipped.
  bool converged = false;
  LocalStop local_stop_kind = LocalStop::skipped_budget;
  std::string local_stop;               // why the local stage stopped, in words
};

// Global stage: a maximin Latin hypercube of the normalised box with a quarter of the evaluations
// (at least 2d + 1), then Ceres trust-region Gauss-Newton (Powell's dogleg, radius 0.2 of the box at first) on
// the residual vector from the best point, clamped to the box, forward differences of kJacobianStep,
// stopping when an iteration gains less than a tenth of the objective's replica noise.
// budget counts simulations, including the d evaluations parameter_uncertainty needs afterwards:
// each evaluation costs seeds x targets of them.
CalibrationResult calibrate(Objective& objective, const CalibrationProblem& problem, long budget_simulations,
                            const std::function<void(size_t k, size_t max, const Evaluation&, const Evaluation& best)>& progress = {},
                            const LeastSquaresOptions& options = {});

// Parameter uncertainty at the optimum from the Jacobian J of the residual vector (forward
// differences of step_unit in the normalised space, into the box).
// Two kinds, reported side by side:
// - fit: s^2 (J^T J)^-1 (Ceres Covariance, dense SVD), s^2 = |r|^2 / (m - p): how well the curve
//   pins the parameters given the misfit, treating residuals as independent;
// - packing: A S A^T (1/R + 1/target_replicas), A = (J^T J)^-1 J^T, S the covariance over the R
//   replicas of their residual vectors: how far the estimate moves when the simulated packings (and
//   the target's own packings, for DEM-made targets) are drawn again. Correlated along the curve, as
//   packing noise is; needs R >= 2.
// The 95 % interval is t(0.975, R - 1) sqrt(fit^2 + packing^2) (t(0.975, m - p) fit alone for R = 1).
struct ParameterUncertainty {
  bool ok = false;
  std::string message;
  std::vector<double> standard_errors;             // fit kind, physical units
  std::vector<double> packing_standard_errors;     // packing kind, physical units (NaN if R < 2)
  std::vector<double> interval_halfwidths;         // 95 %, physical units
  std::vector<std::vector<double>> correlation;    // p x p, of the fit covariance
  // Per parameter: "identified", or "not identified: <why>" when the 95 % interval spans more than
  // half the box (kUnidentifiedBoxFraction, in the normalised space) or when, linearised across the
  // whole box, the fitted curve moves less than the replicas' noise on the mean curve (the curve
  // cannot tell that parameter's values apart; the interval there would look tight, since Ceres'
  // pseudo-inverse gives a zero Jacobian column zero variance, and mean nothing).
  std::vector<std::string> identification;
  long simulations = 0;                            // run for the Jacobian (not from the registry)
  bool identified(size_t i) const { return i < identification.size() && identification[i] == "identified"; }
};
constexpr double kUnidentifiedBoxFraction = 0.5;
ParameterUncertainty parameter_uncertainty(Objective& objective, const CalibrationProblem& problem,
                                           const std::vector<double>& best_physical, double step_unit = kJacobianStep);

// An interval from the linearisation at a point that is not an optimum means nothing: when the local
// stage did not converge, every parameter is marked "not identified" with the reason.
void mark_unconverged(const CalibrationResult& result, ParameterUncertainty& uncertainty);

std::string evaluations_csv(const CalibrationProblem& problem, const CalibrationResult& result);
std::string best_json(const CalibrationProblem& problem, const CalibrationResult& result, long simulations,
                      const ParameterUncertainty& uncertainty);

}  // namespace demcal
