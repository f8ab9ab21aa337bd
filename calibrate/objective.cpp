#include "objective.hpp"

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>

#include "replication.hpp"
#include "run_h5.hpp"
#include "statistics.hpp"

namespace demcal {

namespace {
// Mean squared normalised residual of one target against simulated q (and eps_v, and broken-bond
// fraction) values; each quantity is scaled by its largest target value (the broken fraction by at
// least 0.05, so that a target with almost nothing broken does not magnify noise). The
// residuals appended to out carry the weight 1/sqrt(count), so that their squares sum to the
// misfit and a least-squares solver minimises exactly the objective.
double target_misfit(const LabCurve& t, const std::vector<double>& q, const std::vector<double>& ev,
                     const std::vector<double>& bb, std::vector<double>* out = nullptr) {
  double q_scale = 0, ev_scale = 0, bb_scale = 0.05;
  for (double v : t.q_pa) q_scale = std::max(q_scale, std::abs(v));
  for (double v : t.volumetric_strain) ev_scale = std::max(ev_scale, std::abs(v));
  for (double v : t.broken_bond_fraction) bb_scale = std::max(bb_scale, v);
  std::vector<double> r;
  for (size_t i = 0; i < t.q_pa.size(); ++i) r.push_back((q[i] - t.q_pa[i]) / q_scale);
  if (ev_scale > 0)
    for (size_t i = 0; i < t.volumetric_strain.size(); ++i) r.push_back((ev[i] - t.volumetric_strain[i]) / ev_scale);
  for (size_t i = 0; i < t.broken_bond_fraction.size(); ++i) r.push_back((bb[i] - t.broken_bond_fraction[i]) / bb_scale);
  const double weight = 1.0 / std::sqrt(static_cast<double>(r.size()));
  double sum = 0;
  for (double x : r) {
    sum += (weight * x) * (weight * x);
    if (out) out->push_back(weight * x);
  }
  return sum;
}
}  // namespace

Objective::Objective(CalibrationProblem problem, Registry& registry, Parallelism parallelism, std::string physics_id,
                     std::function<void(const std::string&)> log)
    : problem_(std::move(problem)), registry_(registry), parallelism_(parallelism), physics_id_(std::move(physics_id)),
      log_(std::move(log)) {
  // Everything that changes the sequence of evaluations names the study.
  std::string id = problem_identity(problem_);
  for (uint64_t s : problem_.seeds) id += std::to_string(s) + " ";
  study_id_ = registry_.ensure_study("calibration", problem_.spec_path + " " + content_hash(id), "calibrate");
  // The table holds the latest calibration of this problem: a rerun (after a kill, or with another
  // budget) writes its evaluations afresh, replaying stored runs, so no stale row outlives it.
  registry_.clear_evaluations(study_id_);
}

Evaluation Objective::evaluate(const std::vector<double>& x) {
  Evaluation e;
  e.parameters = x;
  std::vector<ReplicaTask> tasks;
  for (const LabCurve& t : problem_.targets)
    for (uint64_t seed : problem_.seeds) tasks.push_back(target_task(problem_, x, t, seed, fmt::format("{} seed {}", t.path, seed)));
  ReplicationLog quiet;  // per-run lines would drown the calibration log
  const auto outcomes = run_replicas(tasks, parallelism_, registry_, study_id_, physics_id_, quiet);
  for (const auto& o : outcomes) (o.from_cache ? e.cached : e.simulated) += 1;
  simulations_run_ += e.simulated;

  const size_t reps = problem_.seeds.size();
  std::vector<double> per_replica(reps, 0.0);
  e.replica_residuals.assign(reps, {});
  last_replica_q_.assign(problem_.targets.size(), {});
  last_replica_ev_.assign(problem_.targets.size(), {});
  for (size_t t = 0; t < problem_.targets.size(); ++t) {
    const LabCurve& lab = problem_.targets[t];
    std::vector<double> q_mean(lab.axial_strain.size(), 0.0), ev_mean(lab.axial_strain.size(), 0.0),
        bb_mean(lab.axial_strain.size(), 0.0);
    for (size_t r = 0; r < reps; ++r) {
      const StoredRun& run = outcomes[t * reps + r].run;
      if (!run.outcome.ok()) {
        e.feasible = false;
        e.infeasible_reason = run.outcome.text();
        e.objective = kInfeasiblePenalty;
        e.replica_residuals.clear();
        if (log_) log_("infeasible point (penalty " + fmt::format("{:.17g}", kInfeasiblePenalty) + "): " + run.outcome.text());
        record(e);
        return e;
      }
      const SimulatedSeries sim = simulated_series(read_run_h5(registry_.curve_path(run.key)), lab);
      for (size_t i = 0; i < sim.q.size(); ++i) q_mean[i] += sim.q[i] / reps, ev_mean[i] += sim.ev[i] / reps;
      for (size_t i = 0; i < sim.bb.size(); ++i) bb_mean[i] += sim.bb[i] / reps;
      last_replica_q_[t].push_back(sim.q);
      last_replica_ev_[t].push_back(sim.ev);
      per_replica[r] += target_misfit(lab, sim.q, sim.ev, sim.bb, &e.replica_residuals[r]);
    }
    e.objective += target_misfit(lab, q_mean, ev_mean, bb_mean, &e.residuals);
  }
  e.replica_sd = reps > 1 ? sample_stats(per_replica).sd : 0.0;
  record(e);
  return e;
}

void Objective::record(const Evaluation& e) {
  if (stage_.empty()) return;
  EvaluationRow row;
  row.evaluation = ++recorded_;
  row.stage = stage_;
  nlohmann::ordered_json parameters = nlohmann::ordered_json::object();
  for (size_t i = 0; i < e.parameters.size(); ++i) parameters[problem_.parameters[i].name] = e.parameters[i];
  row.parameters_json = parameters.dump();
  for (uint64_t s : problem_.seeds) row.seeds += fmt::format("{}{}", row.seeds.empty() ? "" : " ", s);
  row.objective = e.objective, row.replica_sd = e.replica_sd, row.status = e.status_text();
  row.simulated = e.simulated, row.cached = e.cached;
  registry_.store_evaluation(study_id_, row);
}

}  // namespace demcal
