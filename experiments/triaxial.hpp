#pragma once
// The drained triaxial test of the seed papers (DESIGN.md, "The triaxial test"):
// 1. a loose random cloud in a cube at the initial solid fraction;
// 2. isotropic compression: six stress-servo walls at sigma3, friction phi_iso, until every wall is
//    within stress_tolerance of sigma3 and the unbalanced-force ratio is below the criterion;
// 3. friction switched to phi_shr on particles and existing contacts; strains zeroed;
// 4. shearing: the two axial (z) walls at the true strain rate, four lateral servo walls at sigma3,
//    to the final engineering axial strain.
#include <cmath>
#include <functional>
#include <string>
#include <vector>

#include "engine.hpp"
#include "curve_row.hpp"
#include "run_status.hpp"
#include "sample.hpp"
#include "spec.hpp"

namespace demcal {

// What a running test tells a terminal. Each test fills the fields of its phase; the rest stay 0.
struct Progress {
  const char* phase = "";  // triaxial: "compression", "fouling" (fines growing, then relaxing), "shearing";
                           // shear box: "consolidation", "shearing"; heap: its own phases
  long step = 0;
  double steps_per_s = 0;
  double seconds_left = -1;            // estimate; negative when unknown
  double unbalanced = 0;               // unbalanced-force ratio: triaxial compression, shear-box consolidation
  double kinetic_energy_ratio = 0;     // heap: kinetic energy over its value at rest
  double axial_strain = 0, q_pa = 0;   // triaxial shearing
  double shear_strain = 0;             // shear-box shearing: shear displacement over the box length
  double shear_stress_pa = 0;          // shear-box shearing: tau
  double normal_stress_pa = 0;         // shear-box consolidation: the top plate's stress
};
using ProgressFn = std::function<void(const Progress&)>;

// Non-empty (the message) when the spec sets triaxial.relative_density, which only the sweep and
// calibrate-density resolve: every other command refuses it before anything runs.
std::string relative_density_refusal(const TriaxialSpec& spec);

struct TriaxialResult {
  Outcome outcome;  // ok, failed (numerical), or bad_input (SampleError)
  std::vector<CurveRow> curve;
  size_t particles = 0;        // grains (a clump is one)
  size_t spheres = 0;          // spheres the engine moves: a clump's members, and any fines
  double e0 = 0;               // void ratio at the end of isotropic compression
  long compression_steps = 0;
  long shear_steps = 0;
  long shear_neighbor_builds = 0;  // Verlet list rebuilds while shearing
  double dt_s = 0;
  double wall_seconds = 0;
  double shear_wall_seconds = 0;
  double inertial_number = 0;  // strain_rate * d_mean * sqrt(rho / sigma3); with fines, the larger of theirs and the skeleton's
  size_t fines = 0;            // fouling: fines inserted before shearing (0: clean)
  double vci = NAN;            // fouling: the void contaminant index achieved (NaN: clean)
  std::vector<std::string> warnings;
  bool ok() const { return outcome.ok(); }
};


// Runs the whole test. Bad specs are caught by parse_spec, samples the spec cannot give come back as
// bad_input (status "bad input: ..."); numerical trouble comes back as status "failed: ..." with the
// curve cleared and the phase, the likely cause and the keys that control it; never an exception.
// threads_per_run: OpenMP threads for the engine's stages (Model::threads); the result's bits do
// not depend on it.
// Called at every curve row of the shearing phase (its first at zero strain, after compression
// and any fouling), with the State as it is then: for measurements of the contact network
// (engine/fabric.hpp). It sees the State only; the run's bits do not depend on it.
using ShearObserver = std::function<void(const Model&, const State&, const CurveRow&)>;

TriaxialResult run_triaxial(const TriaxialSpec& spec, uint64_t seed, const ProgressFn& progress = {},
                            int threads_per_run = 1, const ShearObserver& observer = {});

// Phase 2 alone: servo all six walls to sigma3 at friction phi_iso until the stability criterion
// holds. Returns "" on success or the reason it failed. Used by the test and by density targeting.
std::string compress_isotropically(const TriaxialSpec& spec, const Model& model, State& state,
                                   const ProgressFn& progress = {});
// The loop of phase 2 at the State's friction: all six walls servo to sigma3 until every wall is
// within stress_tolerance and the unbalanced ratio below the criterion, or until max_steps (the
// State's step count). "" on success, else why not, naming `phase`.
// The drained shear of a compressed sample: the lateral walls held at sigma3, the axial ones at the
// spec's strain rate to its final strain; appends the curve to res. Returns why it failed, or "".
std::string shear_triaxially(const TriaxialSpec& spec, const Model& model, State& state, TriaxialResult& res,
                             const ProgressFn& progress = {}, const ShearObserver& observer = {});
std::string servo_until_stable(const TriaxialSpec& spec, const Model& model, State& state, long max_steps, const char* phase,
                               const ProgressFn& progress = {});

}  // namespace demcal
