#include "bayes_dem.hpp"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <cmath>

#include "replication.hpp"
#include "run_h5.hpp"
#include "run_outputs.hpp"
#include "summaries.hpp"

namespace demcal {

DemSimulator::DemSimulator(CalibrationProblem problem, uint64_t first_seed, Registry& registry, Parallelism parallelism, std::string physics_id,
                           const std::string& study_kind)
    : problem_(std::move(problem)), first_seed_(first_seed), registry_(registry), parallelism_(parallelism), physics_id_(std::move(physics_id)) {
  // The study holds every run of this problem's Bayesian calibration (named by the whole problem).
  const bool prediction = study_kind == "prediction";
  const std::string id = problem_identity(problem_) + (prediction ? "predict" : "bayes") + ", first seed " + std::to_string(first_seed_) + "\n";
  study_id_ = registry_.ensure_study(study_kind, problem_.spec_path + (prediction ? " predict " : " bayes ") + content_hash(id),
                                     prediction ? "predict" : "calibrate --method bayes");
}

std::vector<double> DemSimulator::physical(const std::vector<double>& u) const {
  std::vector<double> x(u.size());
  for (size_t i = 0; i < u.size(); ++i) x[i] = from_unit(problem_.parameters[i], u[i]);
  return x;
}

std::vector<std::string> lab_summary_names(const LabCurve& lab) {
  return lab.shear_box ? shear_summary_names(!lab.volumetric_strain.empty())
                       : curve_summary_names(!lab.volumetric_strain.empty(), !lab.broken_bond_fraction.empty());
}

BayesProblem bayes_problem(const CalibrationProblem& problem, bool conditions) {
  BayesProblem b;
  if (conditions) b.block_conditions = target_conditions(problem).unit;
  b.dimension = problem.parameters.size();
  for (size_t t = 0; t < problem.targets.size(); ++t) {
    const LabCurve& lab = problem.targets[t];
    const std::vector<std::string> names = lab_summary_names(lab);
    const std::vector<double> s = curve_summaries(lab.axial_strain, lab.q_pa, lab.volumetric_strain, lab.broken_bond_fraction);
    for (size_t j = 0; j < names.size(); ++j) {
      // Named by confining stress, and by file too where two targets of one kind share one.
      size_t same_stress = 0;
      for (const LabCurve& other : problem.targets)
        same_stress += other.confining_pa == lab.confining_pa && lab_summary_names(other) == names;
      b.summary_names.push_back(problem.targets.size() == 1 ? names[j]
                                : same_stress == 1 ? fmt::format("{}@{:g}kPa", names[j], lab.confining_pa / 1e3)
                                                   : fmt::format("{}@{:g}kPa:{}", names[j], lab.confining_pa / 1e3, lab_file_label(lab.path)));
      b.summary_block.push_back(static_cast<int>(t));
      b.observed.push_back(s[j]);
      // A broken fraction can be the same (zero) in every replicate: its noise is at least 1 % of the bonds.
      b.noise_floor_variance.push_back(names[j] == "broken_end" ? 1e-4 : 0.0);
      if (!std::isfinite(s[j]))
        throw SpecError(lab.path + (lab.shear_box ? ": the lab curve has no positive peak shear stress to summarise"
                                                  : ": the lab curve has no positive peak deviator stress to summarise"));
    }
  }
  return b;
}

std::vector<double> TargetConditions::to_unit(const std::vector<double>& x) const {
  std::vector<double> u;
  for (size_t i = 0; i < names.size(); ++i)
    u.push_back(log_scale[i] ? std::log(x[i] / lower[i]) / std::log(upper[i] / lower[i]) : (x[i] - lower[i]) / (upper[i] - lower[i]));
  return u;
}

double target_condition_value(const std::string& name, const LabCurve& t) {
  return name == "confining_pa" ? t.confining_pa : name == "void_ratio" ? t.void_ratio : t.relative_density;
}

TargetConditions target_conditions(const CalibrationProblem& pr) {
  const std::vector<LabCurve>& ts = pr.targets;
  if (ts.size() < 2) throw SpecError("--emulate-conditions: a calibration over conditions needs two or more targets");
  for (const LabCurve& t : ts)
    if (lab_summary_names(t) != lab_summary_names(ts.front()))
      throw SpecError(fmt::format("--emulate-conditions: every target needs the same summaries, and {} gives {} where {} gives {}", t.path,
                                  fmt::join(lab_summary_names(t), " "), ts.front().path, fmt::join(lab_summary_names(ts.front()), " ")));
  bool all_e = true, all_dr = true;
  for (const LabCurve& t : ts) all_e = all_e && t.void_ratio >= 0, all_dr = all_dr && t.relative_density >= 0;
  TargetConditions c;
  auto add = [&](const std::string& name, bool log_scale, auto value) {
    double lo = INFINITY, hi = -INFINITY;
    for (const LabCurve& t : ts) lo = std::min(lo, value(t)), hi = std::max(hi, value(t));
    if (!(hi - lo > 1e-9 * std::max(1.0, std::abs(hi)))) return;  // the same for every target
    c.names.push_back(name), c.lower.push_back(lo), c.upper.push_back(hi), c.log_scale.push_back(log_scale);
  };
  add("confining_pa", true, [](const LabCurve& t) { return t.confining_pa; });
  if (all_e) add("void_ratio", false, [](const LabCurve& t) { return t.void_ratio; });
  else if (all_dr) add("relative_density", false, [](const LabCurve& t) { return t.relative_density; });
  if (c.names.empty())
    throw SpecError("--emulate-conditions: the targets share one confining stress and no state that differs between them; "
                    "there is no condition to emulate over");
  for (const LabCurve& t : ts) {
    std::vector<double> x;
    for (const std::string& n : c.names)
      x.push_back(target_condition_value(n, t));
    c.unit.push_back(c.to_unit(x));
  }
  return c;
}

std::string target_conditions_markdown(const TargetConditions& c, size_t targets) {
  std::string ranges;
  for (size_t i = 0; i < c.names.size(); ++i)
    ranges += fmt::format("{}`{}` from {:g} to {:g}{}", i ? ", " : "", c.names[i], c.lower[i], c.upper[i], c.log_scale[i] ? " (log scale)" : "");
  return fmt::format(
      "Control inputs: the emulators are functions of the parameters and of each test's conditions ({}), so that every DEM "
      "run simulates one of the {} targets, at its own conditions, and the likelihood reads the emulators at each target's. "
      "The packing noise is pooled over the targets' replicates (each about its own mean).\n\n",
      ranges, targets);
}

std::vector<RunResult> DemSimulator::operator()(const std::vector<RunRequest>& requests) {
  std::vector<std::vector<double>> points;
  for (const RunRequest& r : requests) points.push_back(physical(r.unit));
  return run_at(requests, points);
}

std::vector<RunResult> DemSimulator::run_at(const std::vector<RunRequest>& requests, const std::vector<std::vector<double>>& points) {
  const size_t nt = problem_.targets.size();
  std::vector<ReplicaTask> tasks;
  // With control inputs a request runs only its block's target.
  auto runs_target = [&](const RunRequest& r, size_t t) { return r.block < 0 || static_cast<size_t>(r.block) == t; };
  for (size_t k = 0; k < requests.size(); ++k) {
    const RunRequest& r = requests[k];
    const std::vector<double>& x = points.at(k);
    for (size_t t = 0; t < nt; ++t) {
      if (!runs_target(r, t)) continue;
      const uint64_t seed = first_seed_ + static_cast<uint64_t>(r.seed_index) * nt + t;
      tasks.push_back(target_task(problem_, x, problem_.targets[t], seed, fmt::format("{} {} seed {}", r.round, problem_.targets[t].path, seed)));
    }
  }
  ReplicationLog log;  // no per-run lines: they would drown the calibration's
  log.progress = progress_;
  const auto outcomes = run_replicas(tasks, parallelism_, registry_, study_id_, physics_id_, log);
  std::vector<RunResult> results;
  size_t next = 0;  // the task of (request k, target t), in the order they were made
  for (size_t k = 0; k < requests.size(); ++k) {
    RunResult res;
    res.ok = true;
    res.status = "ok";
    RunCurves rc;
    for (size_t t = 0; t < nt; ++t) {
      if (!runs_target(requests[k], t)) {
        rc.q_pa.push_back({}), rc.ev.push_back({});
        continue;
      }
      const ReplicaOutcome& o = outcomes[next];
      const ReplicaTask& task = tasks[next++];
      (o.from_cache ? cached_ : simulated_) += 1;
      rc.keys.push_back(o.run.key);
      rc.seeds.push_back(task.seed);
      const LabCurve& lab = problem_.targets[t];
      if (!o.run.outcome.ok()) {
        res.ok = false;
        res.status = fmt::format("target {}: {}", lab.path, o.run.outcome.text());
        rc.q_pa.push_back({}), rc.ev.push_back({});
        const size_t count = lab_summary_names(lab).size();
        res.summaries.insert(res.summaries.end(), count, NAN);
        continue;
      }
      const SimulatedSeries sim = simulated_series(read_run_h5(registry_.curve_path(o.run.key)), lab);
      const std::vector<double> s =
          curve_summaries(lab.axial_strain, sim.q, lab.volumetric_strain.empty() ? std::vector<double>{} : sim.ev, sim.bb);
      res.summaries.insert(res.summaries.end(), s.begin(), s.end());
      rc.q_pa.push_back(sim.q), rc.ev.push_back(sim.ev);
    }
    curves_[requests[k].seed_index] = rc;
    results.push_back(std::move(res));
  }
  return results;
}

}  // namespace demcal
