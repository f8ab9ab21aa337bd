#include "calibration.hpp"

#include <nlohmann/json.hpp>

#include <exception>

#include <fmt/format.h>
#include <ceres/ceres.h>
#include <Eigen/Dense>

#include <algorithm>
#include <cmath>
#include <optional>
#include <cstdlib>
#include <filesystem>

#include "bayes.hpp"  // maximin_lhs
#include "run_h5.hpp"
#include "statistics.hpp"

namespace demcal {

namespace {
// Shared by both stages: every objective call goes through here, so the budget, the evaluation
// list and the progress line see all of them.
struct Driver {
  Objective& objective;
  const CalibrationProblem& problem;
  CalibrationResult& result;
  size_t max_evals;
  std::string stage;
  const std::function<void(size_t, size_t, const Evaluation&, const Evaluation&)>& progress;
  // An exception from an evaluation (bad input found in a sample, a run that cannot be stored):
  // the optimisers are stopped (NLopt and Ceres would swallow or mangle it) and it is rethrown.
  std::exception_ptr error;

  bool budget_left(size_t evaluations = 1) const { return result.evaluations.size() + evaluations <= max_evals; }
  const Evaluation& best() const { return result.evaluations[result.best]; }
  // The normalised point of each evaluation: a point is found again by it exactly (the physical
  // values do not round-trip through to_unit bit for bit, and a changed last bit is another run).
  std::vector<std::vector<double>> units;
  const Evaluation& evaluate_unit(const std::vector<double>& u) {
    units.push_back(u);
    std::vector<double> x(u.size());
    for (size_t i = 0; i < u.size(); ++i) x[i] = from_unit(problem.parameters[i], u[i]);
    result.evaluations.push_back(objective.evaluate(x));
    result.stages.push_back(stage);
    const Evaluation& e = result.evaluations.back();
    if (e.objective < best().objective) result.best = result.evaluations.size() - 1;
    if (progress) progress(result.evaluations.size(), max_evals, e, best());
    return e;
  }
};

// The residual vector for Ceres, in the normalised space, with a forward-difference Jacobian of a
// fixed step pointing into the box (DEM curves are rough at small steps: a step much smaller than
// about 0.05 of the range differentiates packing noise). Evaluations past the budget fail, which
// Ceres treats as an unusable step; the callback below ends the solve before that normally happens.
class LocalResiduals : public ceres::CostFunction {
 public:
  LocalResiduals(Driver& d, size_t m, double step) : d_(d), step_(step) {
    set_num_residuals(static_cast<int>(m));
    mutable_parameter_block_sizes()->push_back(static_cast<int32_t>(d.problem.parameters.size()));
  }
  bool Evaluate(double const* const* params, double* residuals, double** jacobians) const override {
    const size_t p = d_.problem.parameters.size(), m = static_cast<size_t>(num_residuals());
    // The box is kept by clamping rather than by Ceres' bounds: with bounds Ceres line-searches each
    // step, and every line-search point costs a Jacobian. Beyond the box the residuals are those at
    // its face, already stored, so a step out of the box costs nothing and fails.
    std::vector<double> u(params[0], params[0] + p);
    for (double& x : u) x = std::clamp(x, 0.0, 1.0);
    std::vector<double> r0;
    if (!at(u, r0)) return false;
    std::copy(r0.begin(), r0.end(), residuals);
    if (jacobians && jacobians[0])
      for (size_t j = 0; j < p; ++j) {
        std::vector<double> v = u;
        const double h = u[j] + step_ <= 1.0 ? step_ : -step_;
        v[j] = u[j] + h;
        std::vector<double> r;
        if (!at(v, r)) return false;
        for (size_t i = 0; i < m; ++i) jacobians[0][i * p + j] = (r[i] - r0[i]) / h;
      }
    return true;
  }

 private:
  bool at(const std::vector<double>& u, std::vector<double>& r) const {
    // A point already evaluated costs nothing (its runs are stored): reuse it without spending budget.
    for (size_t k = 0; k < d_.units.size(); ++k)
      if (d_.units[k] == u) {
        r = d_.result.evaluations[k].residuals;
        return r.size() == static_cast<size_t>(num_residuals());
      }
    if (!d_.budget_left() || d_.error) return false;
    try {
      r = d_.evaluate_unit(u).residuals;
    } catch (...) {
      d_.error = std::current_exception();
      return false;
    }
    return r.size() == static_cast<size_t>(num_residuals());  // infeasible: a failed step for Ceres
  }
  Driver& d_;
  double step_;
};

// Ends the local stage when an iteration gains less than a tenth of the replica noise of the
// objective (more iterations would fit the packings, not the target), when failed steps have shrunk
// the trust region below half the finite-difference step (the model cannot resolve smaller steps),
// or when the budget cannot pay for another step and Jacobian.
class NoiseStop : public ceres::IterationCallback {
 public:
  NoiseStop(const Driver& d, const LeastSquaresOptions& o, std::optional<LocalStop>& why) : d_(d), o_(o), why_(why) {}
  ceres::CallbackReturnType operator()(const ceres::IterationSummary& s) override {
    if (d_.error) return ceres::SOLVER_ABORT;
    if (s.iteration == 0) return ceres::SOLVER_CONTINUE;
    const double noise = d_.best().replica_sd / std::sqrt(static_cast<double>(d_.problem.seeds.size()));
    if (s.step_is_successful && 2 * s.cost_change < o_.noise_stop_fraction * noise) why_ = LocalStop::noise_floor;
    else if (s.trust_region_radius < 0.5 * o_.jacobian_step) why_ = LocalStop::below_jacobian_step;
    else if (!d_.budget_left(1 + d_.problem.parameters.size())) why_ = LocalStop::budget;
    return why_ ? ceres::SOLVER_TERMINATE_SUCCESSFULLY : ceres::SOLVER_CONTINUE;
  }

 private:
  const Driver& d_;
  const LeastSquaresOptions& o_;
  std::optional<LocalStop>& why_;
};
}  // namespace

const char* to_string(LocalStop stop) {
  switch (stop) {
    case LocalStop::converged: return "converged";
    case LocalStop::noise_floor: return "objective stopped improving beyond its replica noise";
    case LocalStop::below_jacobian_step: return "steps shrank below the finite-difference step (the objective is noise at that scale)";
    case LocalStop::budget: return "simulation budget reached";
    case LocalStop::solver_stopped: return "the solver stopped";
    case LocalStop::skipped_infeasible: return "skipped: every point of the global stage was infeasible";
    case LocalStop::skipped_budget: return "skipped: the budget left no room for it";
  }
  return "?";
}

bool LeastSquaresOptions::IsValid(std::string* error) const {
  auto fail = [&](const std::string& m) {
    if (error) *error = m;
    return false;
  };
  if (!(global_share > 0 && global_share <= 1)) return fail("global_share must be in (0, 1]");
  if (!(jacobian_step > 0 && jacobian_step < 0.5)) return fail("jacobian_step must be in (0, 0.5) of the box");
  if (!(initial_trust_region > 0 && initial_trust_region <= max_trust_region)) return fail("initial_trust_region must be in (0, max_trust_region]");
  if (!(max_trust_region > 0)) return fail("max_trust_region must be > 0");
  if (max_local_iterations < 1) return fail("max_local_iterations must be >= 1");
  if (!(parameter_tolerance > 0)) return fail("parameter_tolerance must be > 0");
  if (!(noise_stop_fraction >= 0)) return fail("noise_stop_fraction must be >= 0");
  return true;
}

CalibrationResult calibrate(Objective& objective, const CalibrationProblem& pr, long budget,
                            const std::function<void(size_t, size_t, const Evaluation&, const Evaluation&)>& progress,
                            const LeastSquaresOptions& opt) {
  if (std::string why; !opt.IsValid(&why)) throw std::invalid_argument("LeastSquaresOptions: " + why);
  const unsigned d = static_cast<unsigned>(pr.parameters.size());
  const long per_eval = static_cast<long>(pr.seeds.size() * pr.targets.size());
  CalibrationResult result;
  // The uncertainty's Jacobian (d more evaluations, often all stored already) is paid from the budget too.
  Driver drv{objective, pr, result, static_cast<size_t>(std::max<long>(2, budget / per_eval - d)), "global", progress, nullptr, {}};

  // Global: a maximin Latin hypercube over the unit box with a quarter of the evaluations (at least
  // 2d + 1): it samples the whole box, every parameter at as many levels as points. (DIRECT-L spent
  // this share on its first sweep, the centre and two points per axis: a cross that, on a noisy
  // objective, said little about the corners.) The local stage gets the rest.
  const size_t n_global = std::min(drv.max_evals, std::max<size_t>(2 * d + 1, static_cast<size_t>(opt.global_share * drv.max_evals)));
  objective.set_stage("global");
  std::vector<double> u(d, 0.5);
  for (const std::vector<double>& point : maximin_lhs(n_global, d, 1)) {
    try {
      drv.evaluate_unit(point);
    } catch (...) {
      drv.error = std::current_exception();
      break;
    }
  }
  if (drv.error) std::rethrow_exception(drv.error);
  std::string status = fmt::format("global: maximin design of {} points", n_global);

  // Local: Ceres trust-region Gauss-Newton (dogleg) on the residual vector from the best point, in the box.
  // It uses the residuals' structure, so a few Jacobians reach the minimum along the shallow
  // directions (friction) that a derivative-free local search crawls along.
  const Evaluation start = drv.best();  // a copy: the evaluation list grows below
  if (drv.budget_left(1 + d) && start.feasible) {
    u = drv.units[result.best];
    drv.stage = "local";
    objective.set_stage("local");
    std::optional<LocalStop> stop_kind;
    ceres::Problem problem;
    problem.AddResidualBlock(new LocalResiduals(drv, start.residuals.size(), opt.jacobian_step), nullptr, u.data());
    ceres::Solver::Options options;
    options.linear_solver_type = ceres::DENSE_QR;
    options.trust_region_strategy_type = ceres::DOGLEG;
    // A true trust region in the normalised box (no Jacobi scaling): steps of at most a fifth of
    // the box at first, half at most, so that one bad linearisation cannot throw the search to a face.
    options.jacobi_scaling = false;
    options.initial_trust_region_radius = opt.initial_trust_region;
    options.max_trust_region_radius = opt.max_trust_region;
    options.max_num_iterations = opt.max_local_iterations;
    options.parameter_tolerance = opt.parameter_tolerance;
    options.num_threads = 1;
    options.logging_type = ceres::SILENT;
    NoiseStop stop(drv, opt, stop_kind);
    options.callbacks.push_back(&stop);
    ceres::Solver::Summary summary;
    ceres::Solve(options, &problem, &summary);
    if (drv.error) std::rethrow_exception(drv.error);
    if (!stop_kind) stop_kind = summary.termination_type == ceres::CONVERGENCE ? LocalStop::converged : LocalStop::solver_stopped;
    result.local_stop_kind = *stop_kind;
    result.local_stop = *stop_kind == LocalStop::solver_stopped ? summary.message : to_string(*stop_kind);
    // Converged as far as the packing noise lets it see: Ceres' own convergence or the noise verdicts.
    result.converged = *stop_kind == LocalStop::converged || *stop_kind == LocalStop::noise_floor ||
                       *stop_kind == LocalStop::below_jacobian_step;
    status += "; local: " + result.local_stop;
    // The estimate is the local stage's final point, not the lowest objective seen: the Jacobian's
    // probes sit a fixed step away, and one of them scoring lower is noise at the step's scale.
    std::vector<double> x(d);
    for (unsigned i = 0; i < d; ++i) x[i] = from_unit(pr.parameters[i], std::clamp(u[i], 0.0, 1.0));
    for (size_t k = 0; k < result.evaluations.size(); ++k)
      if (result.evaluations[k].parameters == x && result.evaluations[k].objective <= start.objective) result.best = k;
  } else if (!start.feasible) {
    status += "; local: skipped, every point of the global stage was infeasible";
    result.local_stop_kind = LocalStop::skipped_infeasible;
    result.local_stop = to_string(result.local_stop_kind);
  } else {
    result.local_stop_kind = LocalStop::skipped_budget;
    result.local_stop = to_string(result.local_stop_kind);
    status += "; local: " + result.local_stop;
  }
  objective.set_stage("");
  result.status = status;
  return result;
}

namespace {
// The residual vector, linearised at the optimum: r(u) = r0 + J (u - u0). Ceres' covariance only
// needs the Jacobian at u0, which is computed beforehand by forward differences of a fixed step
// (DEM curves are not smooth at small steps), so Ceres itself triggers no simulations.
class LinearisedResiduals : public ceres::CostFunction {
 public:
  LinearisedResiduals(std::vector<double> r0, std::vector<double> jacobian_row_major, size_t p)
      : r0_(std::move(r0)), j_(std::move(jacobian_row_major)) {
    set_num_residuals(static_cast<int>(r0_.size()));
    mutable_parameter_block_sizes()->push_back(static_cast<int32_t>(p));
  }
  bool Evaluate(double const* const*, double* residuals, double** jacobians) const override {
    std::copy(r0_.begin(), r0_.end(), residuals);
    if (jacobians && jacobians[0]) std::copy(j_.begin(), j_.end(), jacobians[0]);
    return true;
  }

 private:
  std::vector<double> r0_, j_;
};

// The least-squares problem linearised at one point, in the normalised box: the two covariances of
// the estimate (calibration.hpp) and the Gauss-Newton step to the linearisation's own minimum.
struct Linearisation {
  bool ok = false;
  std::string message;          // why not ok
  Eigen::MatrixXd C;             // (J^T J)^-1, Ceres' pseudo-inverse where J is rank-deficient
  Eigen::MatrixXd fit;          // s^2 C
  Eigen::MatrixXd packing;      // A S A^T (1/R + 1/target_replicas), A = C J^T; NaN with one replica
  Eigen::VectorXd newton_step;  // -C J^T r0: to the linearised problem's minimum
  double t = NAN;               // t(0.975, R - 1), or t(0.975, m - p) with one replica
  double noise_rms = 0;         // the replicas' noise on the mean residual vector, rms over its entries
};

Linearisation linearise(const Eigen::MatrixXd& J, const Evaluation& at, double target_replicas) {
  Linearisation lin;
  const size_t m = static_cast<size_t>(J.rows()), p = static_cast<size_t>(J.cols());
  const auto P = static_cast<Eigen::Index>(p);
  std::vector<double> j_row_major(m * p);
  for (size_t i = 0; i < m; ++i)
    for (size_t j = 0; j < p; ++j) j_row_major[i * p + j] = J(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(j));
  std::vector<double> u(p, 0.0);  // a linear model: its covariance does not depend on where it is centred
  ceres::Problem problem;
  problem.AddResidualBlock(new LinearisedResiduals(at.residuals, j_row_major, p), nullptr, u.data());
  ceres::Covariance::Options options;
  options.algorithm_type = ceres::DENSE_SVD;
  options.null_space_rank = -1;  // drop directions the data do not constrain rather than fail
  options.num_threads = 1;
  ceres::Covariance covariance(options);
  std::vector<std::pair<const double*, const double*>> blocks = {{u.data(), u.data()}};
  if (!covariance.Compute(blocks, &problem)) {
    lin.message = "Ceres could not compute the covariance (singular Jacobian)";
    return lin;
  }
  std::vector<double> c(p * p);
  covariance.GetCovarianceBlock(u.data(), u.data(), c.data());
  lin.C = Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(c.data(), P, P);

  const Eigen::VectorXd r0 = Eigen::Map<const Eigen::VectorXd>(at.residuals.data(), static_cast<Eigen::Index>(m));
  lin.fit = lin.C * (r0.squaredNorm() / static_cast<double>(m - p));
  lin.newton_step = -lin.C * (J.transpose() * r0);

  // Packing noise: the replicas' residual vectors about their mean, through A = (J^T J)^-1 J^T.
  const size_t reps = at.replica_residuals.size();
  lin.packing = Eigen::MatrixXd::Constant(static_cast<Eigen::Index>(p), static_cast<Eigen::Index>(p), NAN);
  if (reps >= 2) {
    Eigen::MatrixXd D(m, reps);
    for (size_t r = 0; r < reps; ++r)
      for (size_t i = 0; i < m; ++i) D(i, r) = at.replica_residuals[r][i] - at.residuals[i];
    const Eigen::MatrixXd S = D * D.transpose() / static_cast<double>(reps - 1);
    const Eigen::MatrixXd A = lin.C * J.transpose();
    lin.packing = A * S * A.transpose() * (1.0 / static_cast<double>(reps) + 1.0 / target_replicas);
    lin.noise_rms = std::sqrt(D.squaredNorm() / static_cast<double>(reps - 1) / static_cast<double>(reps) / static_cast<double>(m));
  }
  lin.t = student_t_quantile(0.95, reps >= 2 ? static_cast<int>(reps - 1) : static_cast<int>(m - p));
  lin.ok = true;
  return lin;
}

// The share of a finite-difference Jacobian column's squared size that is packing noise. The
// column is the mean of the replicas' own differences (the residuals are linear in the curve; the
// seeds are common to both points), and like any mean of R draws it carries their spread over R.
// NaN with one replica.
double column_noise_share(const Evaluation& base, const Evaluation& probe, double h, const Eigen::VectorXd& column) {
  const size_t reps = base.replica_residuals.size();
  if (reps < 2 || probe.replica_residuals.size() != reps) return NAN;
  double noise = 0;
  for (size_t i = 0; i < base.residuals.size(); ++i) {
    double mean = 0, sum2 = 0;
    for (size_t r = 0; r < reps; ++r) {
      const double d = (probe.replica_residuals[r][i] - base.replica_residuals[r][i]) / h;
      mean += d, sum2 += d * d;
    }
    mean /= static_cast<double>(reps);
    noise += (sum2 - static_cast<double>(reps) * mean * mean) / static_cast<double>(reps - 1) / static_cast<double>(reps);
  }
  const double size = column.squaredNorm();
  return size > 0 ? noise / size : NAN;
}

std::vector<double> physical_at(const CalibrationProblem& pr, const std::vector<double>& u) {
  std::vector<double> x(u.size());
  for (size_t i = 0; i < u.size(); ++i) x[i] = from_unit(pr.parameters[i], u[i]);
  return x;
}
}  // namespace

ParameterUncertainty parameter_uncertainty(Objective& objective, const CalibrationProblem& pr,
                                           const std::vector<double>& best, double step_unit) {
  ParameterUncertainty out;
  const size_t p = pr.parameters.size();
  const long simulations_before = objective.simulations_run();
  objective.set_stage("jacobian");
  struct StageReset {
    Objective& o;
    ~StageReset() { o.set_stage(""); }
  } reset{objective};
  const Evaluation at_best = objective.evaluate(best);
  const size_t m = at_best.residuals.size();
  if (m <= p) {
    out.message = at_best.residuals.empty() ? "the best point is infeasible" : "fewer residuals than parameters";
    return out;
  }
  std::vector<double> u(p);
  for (size_t i = 0; i < p; ++i) u[i] = to_unit(pr.parameters[i], best[i]);
  const size_t reps = at_best.replica_residuals.size();
  out.jacobian_steps.assign(p, NAN);
  out.jacobian_noise_shares.assign(p, NAN);

  // Jacobian in the normalised space: forward differences pointing into the box. The first step is
  // the local stage's own, so that when the optimum is its last point every run is stored already.
  // A DEM curve is chaotic past its first few per cent of strain, and over a small step a column can
  // be mostly packing noise: Ceres' covariance takes it for signal (for a noise share s the interval
  // narrows by sqrt(1 - s), regression dilution) and the Gauss-Newton step shortens. So the step is
  // doubled, up to kMaxJacobianStep, while the replicas put kJacobianNoiseShareLimit or more of the
  // column down to noise; the signal grows with the step and the noise does not.
  Eigen::MatrixXd J(m, p);
  for (size_t j = 0; j < p; ++j)
    for (double step = step_unit;; step *= 2) {
      std::vector<double> v = u;
      const double h = u[j] + step <= 1.0 ? step : -step;
      v[j] = u[j] + h;
      const Evaluation ev = objective.evaluate(physical_at(pr, v));
      out.simulations = objective.simulations_run() - simulations_before;
      if (ev.residuals.size() != m) {
        out.message = "a point of the finite-difference Jacobian is infeasible";
        return out;
      }
      for (size_t i = 0; i < m; ++i) J(i, j) = (ev.residuals[i] - at_best.residuals[i]) / h;
      out.jacobian_steps[j] = step;
      out.jacobian_noise_shares[j] = column_noise_share(at_best, ev, h, J.col(static_cast<Eigen::Index>(j)));
      if (!(out.jacobian_noise_shares[j] >= kJacobianNoiseShareLimit) || 2 * step > kMaxJacobianStep + 1e-12) break;
    }
  const Linearisation lin = linearise(J, at_best, pr.target_replicas);
  if (!lin.ok) {
    out.message = lin.message;
    return out;
  }
  const Eigen::MatrixXd& C = lin.C;

  out.correlation.assign(p, std::vector<double>(p, NAN));
  for (size_t i = 0; i < p; ++i) {
    const Parameter& par = pr.parameters[i];
    const double dx_du = std::abs(par.log_scale ? best[i] * std::log(par.upper / par.lower) : (par.upper - par.lower));
    const double se_fit = dx_du * std::sqrt(std::max(0.0, lin.fit(i, i)));
    const double se_packing = reps >= 2 ? dx_du * std::sqrt(std::max(0.0, lin.packing(i, i))) : NAN;
    out.standard_errors.push_back(se_fit);
    out.packing_standard_errors.push_back(se_packing);
    out.interval_halfwidths.push_back(lin.t * std::sqrt(se_fit * se_fit + (reps >= 2 ? se_packing * se_packing : 0.0)));
    // Identified? The interval against the normalised box, the curve's sensitivity against its noise.
    const double halfwidth_unit = out.interval_halfwidths.back() / dx_du;
    Identification id;
    if (2.0 * halfwidth_unit > kUnidentifiedBoxFraction)
      id.not_identified = fmt::format("the 95 % interval spans {:.0f} % of the box", std::min(999.0, 200.0 * halfwidth_unit));
    else if (const double hw = out.interval_halfwidths.back(); best[i] - hw < par.lower || best[i] + hw > par.upper)
      // The box, not the data, bounds the estimate: the best fit may lie outside it.
      id.not_identified = fmt::format("the 95 % interval ({:.5g} to {:.5g}) crosses the box's {} bound, "
                                      "{:.5g}, so the fit may lie outside the box (widen it)",
                                      best[i] - hw, best[i] + hw, best[i] - hw < par.lower ? "lower" : "upper",
                                      best[i] - hw < par.lower ? par.lower : par.upper);
    else if (const double moves = J.col(static_cast<Eigen::Index>(i)).norm() / std::sqrt(static_cast<double>(m)); !(moves > lin.noise_rms))
      // The linearised curve's change across the whole box: the column's rms, per unit of the box.
      id.not_identified = fmt::format(
          "across the whole box the linearised curve moves by {:.3g} (rms of the normalised "
          "residuals), no more than the replicas' noise on the mean curve, {:.3g}",
          moves, lin.noise_rms);
    else if (out.jacobian_noise_shares[i] >= 1)
      id.not_identified = fmt::format(
          "its finite-difference Jacobian, over a step of {:.2g} of the box, is no larger than the packing noise it carries "
          "(the replicas' own differences put {:.0f} % of its squared size down to noise), so the linearised interval is not about the curve",
          out.jacobian_steps[i], 100 * out.jacobian_noise_shares[i]);
    else if (out.jacobian_noise_shares[i] >= kJacobianNoiseShareLimit)
      id.notes.push_back(fmt::format("its Jacobian is {:.0f} % packing noise even over a step of {:.2g} of the box, which narrows "
                                     "the interval by about a factor sqrt(1 - {:.2f}) = {:.2f}",
                                     100 * out.jacobian_noise_shares[i], out.jacobian_steps[i], out.jacobian_noise_shares[i],
                                     std::sqrt(1 - out.jacobian_noise_shares[i])));
    // At the least-squares minimum J^T r0 = 0 but for the packings' draw, so the step is that draw,
    // inside t x the packing standard error 95 % of the time (the misfit, orthogonal to J there,
    // adds nothing); longer, the minimum lies elsewhere, whatever stopped the search here.
    out.newton_steps.push_back(from_unit(par, u[i] + lin.newton_step(static_cast<Eigen::Index>(i))) - best[i]);
    if (const double reach = lin.t * se_packing; std::abs(out.newton_steps.back()) > reach)  // false with one replica (NaN)
      id.not_converged = fmt::format("the Gauss-Newton step from the estimate, {:+.4g}, is longer than the packing noise allows "
                                     "at a minimum, {:.4g} (t x its packing standard error), so the least-squares minimum lies elsewhere (the search stopped short of it)",
                                     out.newton_steps.back(), reach);
    out.identification.push_back(id);
    for (size_t j = 0; j < p; ++j) {
      const double d = std::sqrt(C(i, i) * C(j, j));
      out.correlation[i][j] = d > 0 ? C(i, j) / d : NAN;
    }
  }
  out.ok = true;
  return out;
}

void mark_unconverged(const CalibrationResult& result, ParameterUncertainty& u) {
  if (result.converged) return;
  for (Identification& id : u.identification)
    id = Identification{"", "the local stage did not converge (" + result.local_stop + "), so the interval is not about an optimum (raise --budget)", {}};
}

std::string evaluations_csv(const CalibrationProblem& pr, const CalibrationResult& r) {
  std::string t = "evaluation,stage";
  for (const Parameter& p : pr.parameters) t += "," + p.name;
  t += ",objective,replica_sd,simulated,cached,status\n";
  for (size_t k = 0; k < r.evaluations.size(); ++k) {
    const Evaluation& e = r.evaluations[k];
    t += fmt::format("{},{}", k + 1, r.stages[k]);
    for (double x : e.parameters) t += fmt::format(",{:.10g}", x);
    t += fmt::format(",{:.10g},{:.6g},{},{},\"{}\"\n", e.objective, e.replica_sd, e.simulated, e.cached, e.status_text());
  }
  return t;
}

std::string best_json(const CalibrationProblem& pr, const CalibrationResult& r, long simulations,
                      const ParameterUncertainty& u) {
  const Evaluation& b = r.evaluations[r.best];
  auto per_parameter = [&](const std::vector<double>& v) {
    nlohmann::ordered_json t = nlohmann::ordered_json::object();
    for (size_t i = 0; i < pr.parameters.size(); ++i) t[pr.parameters[i].name] = u.ok ? v[i] : NAN;  // NaN: null
    return t;
  };
  nlohmann::ordered_json params = nlohmann::ordered_json::object(), corr = nlohmann::ordered_json::array();
  for (size_t i = 0; i < pr.parameters.size(); ++i) {
    params[pr.parameters[i].name] = b.parameters[i];
    nlohmann::ordered_json row = nlohmann::ordered_json::array();
    for (size_t j = 0; j < pr.parameters.size(); ++j) row.push_back(u.ok ? u.correlation[i][j] : NAN);
    corr.push_back(row);
  }
  nlohmann::ordered_json j;
  j["parameters"] = params;
  j["standard_errors"] = per_parameter(u.standard_errors);
  j["standard_errors_kind"] = "fit: s^2 (J^T J)^-1 at the optimum (Ceres covariance), residuals taken as independent; " +
                              (u.ok ? std::string("ok") : "not available: " + u.message);
  j["packing_standard_errors"] = per_parameter(u.packing_standard_errors);
  j["packing_standard_errors_kind"] =
      "packing noise: the replicas' residual covariance through (J^T J)^-1 J^T, times 1/replicas + 1/target_replicas";
  j["interval_95_halfwidths"] = per_parameter(u.interval_halfwidths);
  j["interval_95_kind"] = "t(0.975, replicas - 1) x sqrt(fit^2 + packing^2)";
  j["gauss_newton_steps"] = per_parameter(u.newton_steps);
  j["gauss_newton_steps_kind"] = "-(J^T J)^-1 J^T r at the estimate, to the linearised problem's minimum; longer than t x the packing standard error: not converged";
  j["jacobian_steps"] = per_parameter(u.jacobian_steps);
  j["jacobian_steps_kind"] = "forward-difference step of each column, in the normalised box: doubled from the local stage's while the column is noisy";
  j["jacobian_noise_shares"] = per_parameter(u.jacobian_noise_shares);
  j["jacobian_noise_shares_kind"] = "of each Jacobian column's squared norm, the part the replicas' own differences put down to packing noise: "
                                    "1 or more, not identified; s below 1 narrows the interval by sqrt(1 - s), which is not corrected";
  nlohmann::ordered_json identification = nlohmann::ordered_json::object();
  for (size_t i = 0; i < pr.parameters.size(); ++i)
    identification[pr.parameters[i].name] = i < u.identification.size() ? u.identification[i].text() : "not available";
  j["identification"] = identification;
  j["identification_kind"] = "not identified when the 95 % interval spans more than half the box or crosses one of its bounds, or when, linearised across "
                             "the whole box, the fitted curve moves less than the replicas' noise on the mean curve, or when its Jacobian column is as much "
                             "packing noise as signal; not converged when the local "
                             "stage did not converge or the Gauss-Newton step at the estimate is longer than the packing noise allows: the interval then means nothing";
  j["correlation"] = corr;
  j["objective"] = b.objective;
  j["objective_replica_sd"] = b.replica_sd;
  j["objective_replica_sd_kind"] = "spread of the single-replica objective at the optimum: the packing-to-packing noise";
  j["replicas"] = pr.seeds.size();
  j["target_replicas"] = pr.target_replicas;
  j["evaluations"] = r.evaluations.size();
  j["simulations"] = simulations;
  j["best_evaluation"] = r.best + 1;
  j["converged"] = r.converged;  // false: the intervals are not about an optimum (see identification)
  j["local_stop"] = r.local_stop;
  j["status"] = r.status;
  return j.dump(2) + "\n";
}

}  // namespace demcal
