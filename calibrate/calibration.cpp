#include "calibration.hpp"

#include <fmt/format.h>
#include <ceres/ceres.h>
#include <nlopt.hpp>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <toml++/toml.h>

#include "run_h5.hpp"
#include "statistics.hpp"

namespace demcal {

Parameter parse_parameter(const std::string& flag) {
  std::vector<std::string> parts;
  size_t start = 0;
  for (size_t i = 0; i <= flag.size(); ++i)
    if (i == flag.size() || flag[i] == ':') parts.push_back(flag.substr(start, i - start)), start = i + 1;
  const std::string usage = "--param " + flag + ": expected name:lower:upper[:log], e.g. material.friction_deg:10:45";
  if (parts.size() < 3 || parts.size() > 4 || parts[0].empty()) throw SpecError(usage);
  Parameter p;
  p.name = parts[0];
  char* end = nullptr;
  p.lower = std::strtod(parts[1].c_str(), &end);
  if (*end != '\0' || parts[1].empty()) throw SpecError(usage);
  p.upper = std::strtod(parts[2].c_str(), &end);
  if (*end != '\0' || parts[2].empty()) throw SpecError(usage);
  if (parts.size() == 4) {
    if (parts[3] != "log" && parts[3] != "linear") throw SpecError(usage + " (scale is log or linear)");
    p.log_scale = parts[3] == "log";
  }
  return p;
}

CalibrationTable load_calibration_table(const std::string& spec_path) {
  toml::table root;
  try {
    root = toml::parse_file(spec_path);
  } catch (const toml::parse_error& e) {
    throw SpecError(spec_path + ": not valid TOML: " + std::string(e.description()));
  }
  CalibrationTable c;
  const toml::table* t = root["calibration"].as_table();
  if (!t) return c;
  const std::filesystem::path folder = std::filesystem::path(spec_path).parent_path();
  for (auto&& [k, v] : *t) {
    const std::string key(k.str()), where = spec_path + ": key 'calibration." + key + "'";
    if (key == "parameters" || key == "targets") {
      const toml::array* a = v.as_array();
      if (!a) throw SpecError(where + ": expected an array of tables");
      for (auto& item : *a) {
        const toml::table* e = item.as_table();
        if (!e) throw SpecError(where + ": expected tables, e.g. { name = \"material.friction_deg\", lower = 10.0, upper = 45.0 }");
        if (key == "parameters") {
          Parameter p;
          auto name = (*e)["name"].value<std::string>();
          auto lo = (*e)["lower"].value<double>(), hi = (*e)["upper"].value<double>();
          const std::string scale = (*e)["scale"].value_or(std::string("linear"));
          if (!name || !lo || !hi || (scale != "linear" && scale != "log"))
            throw SpecError(where + ": each parameter needs name, lower, upper and optionally scale = \"linear\" or \"log\"");
          p.name = *name, p.lower = *lo, p.upper = *hi, p.log_scale = scale == "log";
          c.parameters.push_back(p);
        } else {
          auto file = (*e)["file"].value<std::string>();
          auto pa = (*e)["confining_pa"].value<double>();
          if (!file || !pa) throw SpecError(where + ": each target needs file and confining_pa");
          const std::filesystem::path f(*file);
          c.targets.push_back(read_lab_curve((f.is_absolute() ? f : folder / f).string(), *pa));
        }
      }
    } else if (key == "seeds" || key == "budget") {
      if (!v.is_integer() || *v.value<long>() < 1) throw SpecError(where + ": expected a positive integer");
      if (key == "seeds") c.seeds = static_cast<int>(*v.value<long>());
      else c.budget = *v.value<long>();
    } else {
      throw SpecError(spec_path + ": unknown key 'calibration." + key + "' (known: parameters, targets, seeds, budget)");
    }
  }
  return c;
}

double to_unit(const Parameter& p, double x) {
  return p.log_scale ? std::log(x / p.lower) / std::log(p.upper / p.lower) : (x - p.lower) / (p.upper - p.lower);
}
double from_unit(const Parameter& p, double u) {
  u = std::clamp(u, 0.0, 1.0);
  return p.log_scale ? p.lower * std::pow(p.upper / p.lower, u) : p.lower + u * (p.upper - p.lower);
}

namespace {
std::string value_text(double x) { return fmt::format("{:.17g}", x); }

std::vector<Override> overrides_at(const CalibrationProblem& pr, const std::vector<double>& x, const LabCurve& target) {
  std::vector<Override> o = pr.overrides;
  for (size_t i = 0; i < pr.parameters.size(); ++i) o.push_back({pr.parameters[i].name, value_text(x[i])});
  o.push_back({"triaxial.confining_pa", value_text(target.confining_pa)});
  // Shear a little past the last lab point, so that every point has a simulated neighbour after it.
  o.push_back({"triaxial.final_axial_strain", value_text(std::min(0.6, target.axial_strain.back() + 0.005))});
  return o;
}

// Linear interpolation of a curve column at a strain; the last value beyond the curve's end.
double at_strain(const std::vector<CurveRow>& c, int column, double eps) {
  if (c.empty()) return NAN;
  if (eps <= c.front().axial_strain) return curve_value(c.front(), column);
  for (size_t k = 1; k < c.size(); ++k)
    if (c[k].axial_strain >= eps) {
      const double t = (eps - c[k - 1].axial_strain) / (c[k].axial_strain - c[k - 1].axial_strain);
      return curve_value(c[k - 1], column) + t * (curve_value(c[k], column) - curve_value(c[k - 1], column));
    }
  return curve_value(c.back(), column);
}

// Mean squared normalised residual of one target against simulated q (and eps_v) values; the
// residuals themselves are appended to out when it is given.
double target_misfit(const LabCurve& t, const std::vector<double>& q, const std::vector<double>& ev,
                     std::vector<double>* out = nullptr) {
  double q_scale = 0, ev_scale = 0;
  for (double v : t.q_pa) q_scale = std::max(q_scale, std::abs(v));
  for (double v : t.volumetric_strain) ev_scale = std::max(ev_scale, std::abs(v));
  double sum = 0;
  long count = 0;
  for (size_t i = 0; i < t.q_pa.size(); ++i) {
    const double r = (q[i] - t.q_pa[i]) / q_scale;
    sum += r * r, ++count;
    if (out) out->push_back(r);
  }
  if (ev_scale > 0)
    for (size_t i = 0; i < t.volumetric_strain.size(); ++i) {
      const double r = (ev[i] - t.volumetric_strain[i]) / ev_scale;
      sum += r * r, ++count;
      if (out) out->push_back(r);
    }
  return sum / count;
}
}  // namespace

void check_problem(const CalibrationProblem& pr) {
  if (pr.parameters.empty()) throw SpecError(pr.spec_path + ": no parameters to calibrate (give --param or [calibration] parameters)");
  if (pr.targets.empty()) throw SpecError(pr.spec_path + ": no target curves (give --target FILE@CONFINING_PA or [calibration] targets)");
  if (pr.seeds.empty()) throw SpecError(pr.spec_path + ": calibration needs at least one replica seed");
  for (const Parameter& p : pr.parameters) {
    if (!(p.lower < p.upper)) throw SpecError("parameter " + p.name + ": expected lower < upper");
    if (p.log_scale && !(p.lower > 0)) throw SpecError("parameter " + p.name + ": a log scale needs lower > 0");
    const std::string kind = spec_key_kind(p.name);
    if (kind.empty()) throw SpecError("parameter " + p.name + ": no such spec key (see `demcal keys`)");
    if (kind != "number")
      throw SpecError("parameter " + p.name + ": a calibrated parameter must be a real-valued spec key, this one is " +
                      (kind == "integer" ? "an integer" : "a string"));
    if (p.name == "sample.particles" || p.name == "triaxial.confining_pa")
      throw SpecError("parameter " + p.name + ": not a calibratable parameter (it is set by the study or the target)");
  }
  // Both corners of the box must be valid specs: catches unknown keys and bounds outside a key's range.
  for (double corner : {0.0, 1.0}) {
    std::vector<double> x;
    for (const Parameter& p : pr.parameters) x.push_back(from_unit(p, corner));
    for (const LabCurve& t : pr.targets) load_spec(pr.spec_path, overrides_at(pr, x, t));
  }
}

Objective::Objective(CalibrationProblem problem, Registry& registry, int threads, std::string engine_version,
                     std::function<void(const std::string&)> log)
    : problem_(std::move(problem)), registry_(registry), threads_(threads), engine_version_(std::move(engine_version)),
      log_(std::move(log)) {
  study_id_ = registry_.ensure_study("calibration", problem_.spec_path, "calibrate");
}

Evaluation Objective::evaluate(const std::vector<double>& x) {
  Evaluation e;
  e.parameters = x;
  std::vector<ReplicaTask> tasks;
  for (const LabCurve& t : problem_.targets) {
    const TriaxialSpec spec = load_spec(problem_.spec_path, overrides_at(problem_, x, t));
    for (uint64_t seed : problem_.seeds) tasks.push_back({spec, seed, fmt::format("{} seed {}", t.path, seed)});
  }
  ReplicationLog quiet;  // per-run lines would drown the calibration log
  const auto outcomes = run_replicas(tasks, threads_, registry_, study_id_, engine_version_, quiet);
  for (const auto& o : outcomes) (o.from_cache ? e.cached : e.simulated) += 1;
  simulations_run_ += e.simulated;

  const size_t reps = problem_.seeds.size();
  std::vector<double> per_replica(reps, 0.0);
  last_replica_q_.assign(problem_.targets.size(), {});
  for (size_t t = 0; t < problem_.targets.size(); ++t) {
    const LabCurve& lab = problem_.targets[t];
    std::vector<double> q_mean(lab.axial_strain.size(), 0.0), ev_mean(lab.axial_strain.size(), 0.0);
    for (size_t r = 0; r < reps; ++r) {
      const StoredRun& run = outcomes[t * reps + r].run;
      if (run.status != "ok") {
        e.status = "infeasible: " + run.status;
        e.objective = kInfeasiblePenalty;
        if (log_) log_("infeasible point (penalty " + value_text(kInfeasiblePenalty) + "): " + run.status);
        return e;
      }
      const std::vector<CurveRow> curve = read_run_h5(registry_.curve_path(run.key)).curve;
      std::vector<double> q, ev;
      for (double eps : lab.axial_strain) q.push_back(at_strain(curve, 4, eps)), ev.push_back(at_strain(curve, 1, eps));
      for (size_t i = 0; i < q.size(); ++i) q_mean[i] += q[i] / reps, ev_mean[i] += ev[i] / reps;
      last_replica_q_[t].push_back(q);
      per_replica[r] += target_misfit(lab, q, ev);
    }
    e.objective += target_misfit(lab, q_mean, ev_mean, &e.residuals);
  }
  e.replica_sd = reps > 1 ? sample_stats(per_replica).sd : 0.0;
  return e;
}

namespace {
struct Driver {
  Objective& objective;
  const CalibrationProblem& problem;
  CalibrationResult& result;
  size_t max_evals;
  std::string stage;
  const std::function<void(size_t, size_t, const Evaluation&, const Evaluation&)>& progress;
};

double nlopt_objective(unsigned n, const double* u, double* grad, void* data) {
  (void)grad;  // derivative-free algorithms only
  Driver& d = *static_cast<Driver*>(data);
  if (d.result.evaluations.size() >= d.max_evals) throw nlopt::forced_stop();
  std::vector<double> x(n);
  for (unsigned i = 0; i < n; ++i) x[i] = from_unit(d.problem.parameters[i], u[i]);
  Evaluation e = d.objective.evaluate(x);
  d.result.evaluations.push_back(e);
  d.result.stages.push_back(d.stage);
  if (e.objective < d.result.evaluations[d.result.best].objective) d.result.best = d.result.evaluations.size() - 1;
  if (d.progress) d.progress(d.result.evaluations.size(), d.max_evals, e, d.result.evaluations[d.result.best]);
  return e.objective;
}

std::string run_stage(nlopt::opt& opt, std::vector<double>& u) {
  double f = 0;
  try {
    const nlopt::result r = opt.optimize(u, f);
    switch (r) {
      case nlopt::MAXEVAL_REACHED: return "evaluation budget reached";
      case nlopt::FTOL_REACHED: return "objective stopped improving beyond its replica noise";
      case nlopt::XTOL_REACHED: return "parameters converged";
      default: return "stopped (nlopt code " + std::to_string(static_cast<int>(r)) + ")";
    }
  } catch (const nlopt::forced_stop&) {
    return "simulation budget reached";
  } catch (const nlopt::roundoff_limited&) {
    return "stopped by round-off";
  }
}
}  // namespace

CalibrationResult calibrate(Objective& objective, const CalibrationProblem& pr, long budget,
                            const std::function<void(size_t, size_t, const Evaluation&, const Evaluation&)>& progress) {
  const unsigned d = static_cast<unsigned>(pr.parameters.size());
  const long per_eval = static_cast<long>(pr.seeds.size() * pr.targets.size());
  CalibrationResult result;
  Driver drv{objective, pr, result, static_cast<size_t>(std::max<long>(2, budget / per_eval)), "global", progress};
  const std::vector<double> lo(d, 0.0), hi(d, 1.0);

  // Global: DIRECT-L over the unit box with about half the evaluations.
  nlopt::opt global(nlopt::GN_DIRECT_L, d);
  global.set_lower_bounds(lo);
  global.set_upper_bounds(hi);
  global.set_min_objective(nlopt_objective, &drv);
  global.set_maxeval(static_cast<int>(std::max<size_t>(1, drv.max_evals / 2)));
  std::vector<double> u(d, 0.5);
  std::string status = "global: " + run_stage(global, u);

  // Local: BOBYQA (Subplex for one parameter) from the best point, stopping when the gain is below
  // the noise of a replica mean.
  if (result.evaluations.size() < drv.max_evals) {
    const Evaluation& best = result.evaluations[result.best];
    for (unsigned i = 0; i < d; ++i) u[i] = to_unit(pr.parameters[i], best.parameters[i]);
    nlopt::opt local(d >= 2 ? nlopt::LN_BOBYQA : nlopt::LN_SBPLX, d);
    local.set_lower_bounds(lo);
    local.set_upper_bounds(hi);
    local.set_min_objective(nlopt_objective, &drv);
    local.set_maxeval(static_cast<int>(drv.max_evals - result.evaluations.size()));
    local.set_initial_step(0.05);
    local.set_xtol_abs(1e-3);
    const double noise = best.replica_sd / std::sqrt(static_cast<double>(pr.seeds.size()));
    if (noise > 0) local.set_ftol_abs(0.1 * noise);
    drv.stage = "local";
    status += "; local: " + run_stage(local, u);
  }
  result.status = status;
  return result;
}

namespace {
// The residual vector as a Ceres cost function of the normalised parameters, with a Jacobian by
// central differences of a fixed step (DEM curves are not smooth at small steps).
class ResidualCost : public ceres::CostFunction {
 public:
  ResidualCost(Objective& f, const CalibrationProblem& pr, size_t m, double step) : f_(f), pr_(pr), step_(step) {
    set_num_residuals(static_cast<int>(m));
    mutable_parameter_block_sizes()->push_back(static_cast<int32_t>(pr.parameters.size()));
  }
  bool Evaluate(double const* const* params, double* residuals, double** jacobians) const override {
    const size_t p = pr_.parameters.size(), m = static_cast<size_t>(num_residuals());
    std::vector<double> u(params[0], params[0] + p);
    auto at = [&](const std::vector<double>& uu, std::vector<double>& r) {
      std::vector<double> x(p);
      for (size_t i = 0; i < p; ++i) x[i] = from_unit(pr_.parameters[i], uu[i]);
      Evaluation e = f_.evaluate(x);
      if (e.residuals.size() != m) return false;  // infeasible: Ceres treats it as a failed evaluation
      r = e.residuals;
      return true;
    };
    std::vector<double> r0;
    if (!at(u, r0)) return false;
    std::copy(r0.begin(), r0.end(), residuals);
    if (jacobians && jacobians[0]) {
      for (size_t j = 0; j < p; ++j) {
        // Central where the box allows, one-sided at a bound.
        std::vector<double> up = u, down = u;
        up[j] = std::min(1.0, u[j] + step_);
        down[j] = std::max(0.0, u[j] - step_);
        std::vector<double> ru, rd;
        if (!at(up, ru) || !at(down, rd)) return false;
        for (size_t i = 0; i < m; ++i) jacobians[0][i * p + j] = (ru[i] - rd[i]) / (up[j] - down[j]);
      }
    }
    return true;
  }

 private:
  Objective& f_;
  const CalibrationProblem& pr_;
  double step_;
};
}  // namespace

ParameterUncertainty parameter_uncertainty(Objective& objective, const CalibrationProblem& pr,
                                           const std::vector<double>& best, double step_unit) {
  ParameterUncertainty out;
  const size_t p = pr.parameters.size();
  const Evaluation at_best = objective.evaluate(best);
  const size_t m = at_best.residuals.size();
  if (m <= p) {
    out.message = at_best.residuals.empty() ? "the best point is infeasible" : "fewer residuals than parameters";
    return out;
  }
  std::vector<double> u(p);
  for (size_t i = 0; i < p; ++i) u[i] = to_unit(pr.parameters[i], best[i]);
  ceres::Problem problem;
  problem.AddResidualBlock(new ResidualCost(objective, pr, m, step_unit), nullptr, u.data());
  ceres::Covariance::Options options;
  options.algorithm_type = ceres::DENSE_SVD;
  options.null_space_rank = -1;  // drop directions the data do not constrain rather than fail
  options.num_threads = 1;
  ceres::Covariance covariance(options);
  std::vector<std::pair<const double*, const double*>> blocks = {{u.data(), u.data()}};
  if (!covariance.Compute(blocks, &problem)) {
    out.message = "Ceres could not compute the covariance (singular Jacobian or failed evaluation)";
    return out;
  }
  std::vector<double> c(p * p);
  covariance.GetCovarianceBlock(u.data(), u.data(), c.data());
  double rss = 0;
  for (double r : at_best.residuals) rss += r * r;
  const double s2 = rss / static_cast<double>(m - p);
  out.correlation.assign(p, std::vector<double>(p, NAN));
  for (size_t i = 0; i < p; ++i) {
    const Parameter& par = pr.parameters[i];
    const double dx_du = par.log_scale ? best[i] * std::log(par.upper / par.lower) : (par.upper - par.lower);
    out.standard_errors.push_back(std::abs(dx_du) * std::sqrt(std::max(0.0, s2 * c[i * p + i])));
    for (size_t j = 0; j < p; ++j) {
      const double d = std::sqrt(c[i * p + i] * c[j * p + j]);
      out.correlation[i][j] = d > 0 ? c[i * p + j] / d : NAN;
    }
  }
  out.ok = true;
  return out;
}

std::string evaluations_csv(const CalibrationProblem& pr, const CalibrationResult& r) {
  std::string t = "evaluation,stage";
  for (const Parameter& p : pr.parameters) t += "," + p.name;
  t += ",objective,replica_sd,simulated,cached,status\n";
  for (size_t k = 0; k < r.evaluations.size(); ++k) {
    const Evaluation& e = r.evaluations[k];
    t += fmt::format("{},{}", k + 1, r.stages[k]);
    for (double x : e.parameters) t += fmt::format(",{:.10g}", x);
    t += fmt::format(",{:.10g},{:.6g},{},{},\"{}\"\n", e.objective, e.replica_sd, e.simulated, e.cached, e.status);
  }
  return t;
}

std::string best_json(const CalibrationProblem& pr, const CalibrationResult& r, long simulations,
                      const ParameterUncertainty& u) {
  const Evaluation& b = r.evaluations[r.best];
  auto num = [](double x) { return std::isfinite(x) ? fmt::format("{:.6g}", x) : std::string("null"); };
  std::string params, se, corr;
  for (size_t i = 0; i < pr.parameters.size(); ++i) {
    params += fmt::format("{}    \"{}\": {:.10g}", i ? ",\n" : "", pr.parameters[i].name, b.parameters[i]);
    se += fmt::format("{}    \"{}\": {}", i ? ",\n" : "", pr.parameters[i].name, u.ok ? num(u.standard_errors[i]) : "null");
    std::string row;
    for (size_t j = 0; j < pr.parameters.size(); ++j) row += (j ? ", " : "") + (u.ok ? num(u.correlation[i][j]) : "null");
    corr += fmt::format("{}    [{}]", i ? ",\n" : "", row);
  }
  return fmt::format(
      "{{\n  \"parameters\": {{\n{}\n  }},\n  \"standard_errors\": {{\n{}\n  }},\n  \"correlation\": [\n{}\n  ],\n"
      "  \"standard_errors_kind\": \"fit uncertainty: s^2 (J^T J)^-1 at the optimum (Ceres covariance), given these replicas; {}\",\n"
      "  \"objective\": {:.10g},\n  \"objective_replica_sd\": {:.6g},\n"
      "  \"objective_replica_sd_kind\": \"spread of the single-replica objective at the optimum: the packing-to-packing noise\",\n"
      "  \"evaluations\": {},\n  \"simulations\": {},\n  \"best_evaluation\": {},\n  \"status\": \"{}\"\n}}\n",
      params, se, corr, u.ok ? "ok" : "not available: " + u.message, b.objective, b.replica_sd, r.evaluations.size(),
      simulations, r.best + 1, r.status);
}

}  // namespace demcal
