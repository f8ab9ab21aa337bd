#pragma once
// The least-squares calibration method: a maximin design, then Ceres trust-region Gauss-Newton on
// the objective's residuals (objective.hpp), and the parameter uncertainty at its optimum. The
// problem is in problem.hpp; the Bayesian method, the default, in bayes.hpp.
#include <functional>
#include <string>
#include <vector>

#include "identification.hpp"
#include "objective.hpp"

namespace demcal {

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
// budget counts simulations, including the d evaluations parameter_uncertainty needs afterwards
// (it may add up to 2d more, where a Jacobian column is noisy and its step is doubled): each
// evaluation costs seeds x targets of them.
CalibrationResult calibrate(Objective& objective, const CalibrationProblem& problem, long budget_simulations,
                            const std::function<void(size_t k, size_t max, const Evaluation&, const Evaluation& best)>& progress = {},
                            const LeastSquaresOptions& options = {});

// Parameter uncertainty at the optimum from the Jacobian J of the residual vector (forward
// differences of step_unit in the normalised space, into the box, each column's step doubled up to
// kMaxJacobianStep while the replicas say the column is kJacobianNoiseShareLimit or more noise).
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
  // Per Jacobian column, the share s of its squared norm that the replicas' own differences put
  // down to packing noise (NaN with one replica), at the column's step (normalised; doubled from
  // step_unit up to kMaxJacobianStep while s >= kJacobianNoiseShareLimit). At 1 or more the column is
  // no larger than its noise and the parameter is not identified; below 1 the interval is narrowed
  // by sqrt(1 - s) (regression dilution), which is noted, not corrected.
  std::vector<double> jacobian_noise_shares, jacobian_steps;
  // From the estimate to the minimum of the linearised problem, -(J^T J)^-1 J^T r0, physical units,
  // ending at the box's face if it would leave the box (a shorter step: the check errs towards "converged").
  // At a minimum it is the packing noise's draw, within t x the packing standard error 95 % of the
  // time; longer, the estimate is not the least-squares minimum and that parameter is "not converged".
  std::vector<double> newton_steps;
  std::vector<std::vector<double>> correlation;    // p x p, of the fit covariance
  // Per parameter: identified, or not identified (with why) when the 95 % interval spans more than
  // half the box (kUnidentifiedBoxFraction, in the normalised space), when it crosses a bound of the
  // box (the box, not the data, then holds the estimate in), or when, linearised across the
  // whole box, the fitted curve moves less than the replicas' noise on the mean curve (the curve
  // cannot tell that parameter's values apart; the interval there would look tight, since Ceres'
  // pseudo-inverse gives a zero Jacobian column zero variance, and mean nothing), or when its
  // Jacobian column is no larger than its packing noise (jacobian_noise_shares). "Not converged"
  // when the Gauss-Newton step from the estimate is longer than the packing noise allows (newton_steps).
  std::vector<Identification> identification;
  long simulations = 0;                            // run for the Jacobian (not from the registry)
  bool identified(size_t i) const { return i < identification.size() && identification[i].identified(); }
};
constexpr double kUnidentifiedBoxFraction = 0.5;
constexpr double kJacobianNoiseShareLimit = 0.25;  // noise a third of the signal: the interval narrowed by 13 %
constexpr double kMaxJacobianStep = 0.2;           // of the normalised box: the linearisation's reach
ParameterUncertainty parameter_uncertainty(Objective& objective, const CalibrationProblem& problem,
                                           const std::vector<double>& best_physical, double step_unit = kJacobianStep);

// An interval from the linearisation at a point that is not an optimum means nothing: when the local
// stage did not converge, every parameter is marked "not identified" with the reason.
void mark_unconverged(const CalibrationResult& result, ParameterUncertainty& uncertainty);

std::string evaluations_csv(const CalibrationProblem& problem, const CalibrationResult& result);
std::string best_json(const CalibrationProblem& problem, const CalibrationResult& result, long simulations,
                      const ParameterUncertainty& uncertainty);

}  // namespace demcal
