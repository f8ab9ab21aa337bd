#include "bayes_dem.hpp"

#include <fmt/format.h>

#include "replication.hpp"
#include "run_h5.hpp"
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

BayesProblem bayes_problem(const CalibrationProblem& problem) {
  BayesProblem b;
  b.dimension = problem.parameters.size();
  for (size_t t = 0; t < problem.targets.size(); ++t) {
    const LabCurve& lab = problem.targets[t];
    const std::vector<std::string> names = lab_summary_names(lab);
    const std::vector<double> s = curve_summaries(lab.axial_strain, lab.q_pa, lab.volumetric_strain, lab.broken_bond_fraction);
    for (size_t j = 0; j < names.size(); ++j) {
      b.summary_names.push_back(problem.targets.size() > 1 ? fmt::format("{}@{:g}kPa", names[j], lab.confining_pa / 1e3) : names[j]);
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

std::vector<RunResult> DemSimulator::operator()(const std::vector<RunRequest>& requests) {
  std::vector<std::vector<double>> points;
  for (const RunRequest& r : requests) points.push_back(physical(r.unit));
  return run_at(requests, points);
}

std::vector<RunResult> DemSimulator::run_at(const std::vector<RunRequest>& requests, const std::vector<std::vector<double>>& points) {
  const size_t nt = problem_.targets.size();
  std::vector<ReplicaTask> tasks;
  for (size_t k = 0; k < requests.size(); ++k) {
    const RunRequest& r = requests[k];
    const std::vector<double>& x = points.at(k);
    for (size_t t = 0; t < nt; ++t) {
      const uint64_t seed = first_seed_ + static_cast<uint64_t>(r.seed_index) * nt + t;
      tasks.push_back(target_task(problem_, x, problem_.targets[t], seed, fmt::format("{} {} seed {}", r.round, problem_.targets[t].path, seed)));
    }
  }
  ReplicationLog log;  // no per-run lines: they would drown the calibration's
  log.progress = progress_;
  const auto outcomes = run_replicas(tasks, parallelism_, registry_, study_id_, physics_id_, log);
  std::vector<RunResult> results;
  for (size_t k = 0; k < requests.size(); ++k) {
    RunResult res;
    res.ok = true;
    res.status = "ok";
    RunCurves rc;
    for (size_t t = 0; t < nt; ++t) {
      const ReplicaOutcome& o = outcomes[k * nt + t];
      (o.from_cache ? cached_ : simulated_) += 1;
      rc.keys.push_back(o.run.key);
      rc.seeds.push_back(tasks[k * nt + t].seed);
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
