#pragma once
// Void-ratio targeting (Kumara et al.): the void ratio after isotropic compression falls as the
// compaction friction phi_iso falls. e_min and e_max come from compacting at phi_iso = 0 and 90
// degrees; a target e (or relative density Dr = (e_max - e)/(e_max - e_min)) is reached by solving
// e(phi_iso) = e_target with GSL's Brent bracketing solver, each e(phi_iso) the mean over replicas.
#include <cstdint>
#include <string>
#include <vector>

#include "registry.hpp"
#include "spec.hpp"
#include "statistics.hpp"

namespace demcal {

struct DensityTarget {
  double void_ratio = -1;        // give one of the two
  double relative_density = -1;  // fraction, 0..1
};

struct DensityResult {
  SampleStats e_min, e_max;      // at phi_iso = 0 and 90 degrees
  double target_void_ratio = 0;
  double phi_iso_deg = 0;        // the compaction friction found
  SampleStats e_reached;         // at phi_iso_deg, over the same replicas
  int compressions = 0;          // isotropic compressions run
  int reused = 0;                // void ratios read back from the database instead
  Outcome outcome;
};

// Mean void ratio after isotropic compression at compaction friction phi over the seeds (threads
// in parallel; each compression is independent, so the result does not depend on the count).
SampleStats void_ratio_after_compression(const TriaxialSpec& spec, double phi_iso_deg, const std::vector<uint64_t>& seeds,
                                         int threads, std::string* failure);

// With a registry, every e(phi_iso) evaluation is an `evaluations` row (stage "density", objective =
// mean void ratio, replica_sd = its S) of a study named by the spec, the seeds and the engine
// version; a rerun reads the stored ones back instead of compressing again.
DensityResult target_density(const TriaxialSpec& spec, const DensityTarget& target, const std::vector<uint64_t>& seeds,
                             int threads, double tolerance_deg = 0.1, Registry* registry = nullptr,
                             const std::string& physics_id = "");

std::string density_json(const DensityResult& r);

// A target that carries its own state (LabCurve::void_ratio or relative_density), as resolved.
struct TargetState {
  std::string file;
  double confining_pa = 0;
  bool by_relative_density = false;  // matched through Dr = (e_max - e)/(e_max - e_min), else e directly
  double requested = 0;              // the lab's e0 or Dr
  DensityResult density;             // e_min, e_max, the void ratio aimed at, the friction found, e reached
};

// Each target with its own state gets the compaction friction that reaches it at its own confining
// stress (target_density over `seeds`, at the spec's own values with the problem's --set overrides:
// the packing depends on the compaction friction, hardly on the calibrated parameters), stored in
// the target's resolved_compaction_friction_deg, before any run. SpecError when a state lies
// outside the range [e_min, e_max] the spec reaches at that stress (naming the target and the
// range), when the friction that would reach it is itself calibrated, or the spec sets
// triaxial.relative_density too; std::runtime_error when a compression fails.
struct CalibrationProblem;
std::vector<TargetState> resolve_target_states(CalibrationProblem& problem, const std::vector<uint64_t>& seeds, int threads,
                                               Registry& registry, const std::string& physics_id,
                                               void (*log)(const std::string&) = nullptr);
// The report's section on them: which was matched, the range, the friction found, e reached.
std::string target_states_markdown(const std::vector<TargetState>& states);

}  // namespace demcal
