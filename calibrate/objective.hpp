#pragma once
// The least-squares objective (DESIGN.md, "Calibration"): it sums over targets the mean squared
// residual of the replica-mean simulated q (and eps_v where the target has it) at the target's
// strain points, each normalised by its own scale (max |q_lab|, max |eps_v,lab|); for a direct shear
// target the shear stress and the top plate's rise at its displacements. Replicas use the
// same seeds at every evaluation (common random numbers), so the objective is a deterministic
// function of the parameters. Every simulation goes through the run registry: an interrupted
// calibration, rerun, replays its evaluations from stored runs and simulates only what is missing.
#include <functional>
#include <string>
#include <vector>

#include "problem.hpp"
#include "registry.hpp"
#include "workers.hpp"

namespace demcal {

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
  Objective(CalibrationProblem problem, Registry& registry, Parallelism parallelism, std::string physics_id,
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
  Parallelism parallelism_;
  std::string physics_id_;
  std::function<void(const std::string&)> log_;
  long study_id_;
  std::vector<std::vector<std::vector<double>>> last_replica_q_, last_replica_ev_;
  long simulations_run_ = 0;
  std::string stage_;
  long recorded_ = 0;
};


}  // namespace demcal
