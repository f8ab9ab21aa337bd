#pragma once
// The direct shear test (ASTM D3080; Ngo et al., seed 004, calibrate their fouling material in it):
// 1. the spec's grains (spheres or clumps) inserted at random into a loose square column of the
//    box's footprint, length L along the shear (x), width W;
// 2. consolidation: the top plate (the high z wall) servo-controlled to the normal stress, at the
//    compaction friction, until it holds within triaxial.stress_tolerance and the unbalanced-force
//    ratio is below triaxial.stability_criterion. The box is then split at half the sample's height;
// 3. shearing at the spec's friction: the upper half of the box moves along +x at a constant speed
//    to the final shear strain (displacement / L), the top plate still holding the normal stress.
// Walls: the floor, the top plate and the two y sides are the cell's planes; the four x sides are
// rigid blocks (engine/wall_blocks.hpp) a box length thick, the upper two moving with the upper
// half, so that grains under the upper box's trailing side and over the lower box's leading side
// meet the blocks' faces, as in a real box with a zero gap between its halves. All walls are
// frictionless, as the triaxial cell's; there is no gravity unless shear_box.gravity_m_s2 > 0. The
// top plate is YADE's servo (walls.cpp), its speed capped at 3 H / (3 L + W + H) times
// servo.max_wall_speed_m_s (the cell's x planes stand a box length behind each side).
// The cell's [triaxial] keys that the box uses: compaction_friction_deg, compaction_rolling_friction,
// stability_criterion, stress_tolerance, check_interval_steps, max_compression_steps; the rest of
// [triaxial] (confining stress, strain rate, final strain) is not read.
#include <functional>
#include <string>
#include <vector>

#include "run_status.hpp"
#include "shear_box_records.hpp"
#include "spec.hpp"
#include "triaxial.hpp"  // Progress

namespace demcal {

// The [shear_box] table of a spec (all keys optional). Every default is its row's in kShearBoxKeys (shear_box.cpp): default_shear_box_options() gives them all.
struct ShearBoxOptions {
  double length_m = 0;                // along the shear; ASTM D3080's 60 mm box as Ngo et al.
  double width_m = 0;
  double normal_stress_pa = 0;
  double shear_speed_m_s = 0;         // of the upper half
  double final_shear_strain = 0;      // displacement / length at which shearing stops (Ngo et al.: 10 %)
  double curve_shear_strain_step = 0;
  double gravity_m_s2 = 0;               // along -z; 0 as the triaxial cell
};

// Reads [shear_box] from the spec file, then shear_box.* overrides; SpecError names the file and the key.
ShearBoxOptions load_shear_box_options(const std::string& spec_path, const std::vector<Override>& overrides);
// Every key at its default.
ShearBoxOptions default_shear_box_options();
// One line per [shear_box] key, for `demcal keys`.
std::string describe_shear_box_keys();
// The table with every key, as TOML: appended to the spec's canonical text for the run key.
std::string shear_box_canonical_toml(const ShearBoxOptions& options);

// The metrics of a curve (records/shear_box_records.hpp) at the target normal stress.
ShearBoxMetrics shear_box_metrics(const std::vector<ShearRow>& curve, double target_normal_stress_pa);

struct ShearBoxResult {
  Outcome outcome;  // ok, failed (numerical), or bad_input (the sample cannot be built)
  std::vector<ShearRow> curve;
  size_t grains = 0, spheres = 0;
  double height_m = 0;       // the sample's height after consolidation
  double e0 = 0;             // its void ratio
  double split_height_m = 0; // where the halves meet
  long consolidation_steps = 0, shear_steps = 0;
  double dt_s = 0, wall_seconds = 0;
  double inertial_number = 0;  // (v / 10 d) d sqrt(rho / sigma_n): a shear band ten mean diameters thick
  std::vector<std::string> warnings;
  bool ok() const { return outcome.ok(); }
};

// Called at each curve row with the box's State (for tests and measurements); changes nothing.
using ShearBoxObserver = std::function<void(const Model&, const State&, const ShearRow&)>;

ShearBoxResult run_shear_box(const TriaxialSpec& spec, const ShearBoxOptions& options, uint64_t seed,
                             const ProgressFn& progress = {}, int threads_per_run = 1, const ShearBoxObserver& observer = {});

// Indices of the four side blocks in Walls::blocks.
enum ShearBoxBlock : int { lower_back = 0, lower_front = 1, upper_back = 2, upper_front = 3 };

}  // namespace demcal
