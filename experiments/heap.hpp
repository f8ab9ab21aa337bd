#pragma once
// The heap test (angle of repose), McDowell & Li Fig. 9, as a released column:
// 1. the spec's grains (spheres or clumps, asperities and all) inserted at random into a loose square
//    column inside four walls, over a floor carpeted with fixed spheres (a smooth wall would let
//    grains slide away forever);
// 2. settling under gravity until the grains are at rest;
// 3. the four walls withdrawn outward at a slow speed (a lifted box), so the column slumps into a
//    heap whose flanks stand at the angle of repose, then rest again;
// 4. the angle: the heap's surface (the highest grain top in rings about its axis) fitted by a
//    straight line over its flank, angle = atan(-slope), with the fit's standard error.
// A column released slowly stands for pouring: both build the heap from grains that come to rest on
// its flank; a fast release (a dam break) would give a lower, run-out angle.
#include <string>
#include <vector>

#include "spec.hpp"
#include "triaxial.hpp"  // Progress

namespace demcal {

// The [heap] table of a spec (all keys optional). Every default is its row's in kHeapKeys (heap.cpp): default_heap_options() gives them all.
struct HeapOptions {
  double column_aspect_ratio = 0;    // height / width of the settled column (about)
  double column_solid_fraction = 0;  // of the loose column the grains are inserted into
  double release_speed_m_s = 0;     // outward speed of the four walls
  double gravity_m_s2 = 0;
  double carpet_diameter_factor = 0; // carpet spheres' diameter / the grains' mean diameter
  double rest_kinetic_ratio = 0;    // at rest: translational kinetic energy per grain < ratio * m g d
  double max_time_s = 0;            // simulated time allowed for settling and for the release each
};

// Reads [heap] from the spec file, then heap.* overrides; SpecError names the file and the key.
HeapOptions load_heap_options(const std::string& spec_path, const std::vector<Override>& overrides);
// Every key at its default.
HeapOptions default_heap_options();
// One line per [heap] key, for `demcal keys`.
std::string describe_heap_keys();

struct HeapProfilePoint {
  double radius_m, top_m;  // ring radius about the heap's axis; highest grain top in the ring above the carpet
  bool in_fit;
};

struct HeapResult {
  Outcome outcome;               // ok, failed, or bad_input (the column or its grains cannot be built)
  double angle_deg = 0;          // of the fitted flank
  double angle_se_deg = 0;       // from the fit's slope standard error
  double cone_angle_deg = 0;     // atan(height / toe radius), a cruder second measure
  double height_m = 0;           // heap top above the carpet
  double toe_radius_m = 0;       // the outermost ring with a grain resting on the carpet
  size_t grains = 0, carpet_spheres = 0;
  long settle_steps = 0, release_steps = 0;
  double dt_s = 0, wall_seconds = 0;
  long broken_bonds = 0;
  bool touched_walls = false;    // a grain ended within a diameter of a wall: the heap was cramped
  std::vector<HeapProfilePoint> profile;
  double axis_x_m = 0, axis_y_m = 0, floor_m = 0;  // the heap's axis and the carpet's top
  std::vector<Vec3> sphere_position_m;  // every grain sphere at the end (for plots)
  std::vector<double> sphere_radius_m;
  bool ok() const { return outcome.ok(); }
};

HeapResult run_heap(const TriaxialSpec& spec, const HeapOptions& options, uint64_t seed, const ProgressFn& progress = {},
                    int threads_per_run = 1);

// The surface and its fit, from final sphere positions (exposed for tests): rings of width
// ring_m about (axis_x, axis_y); the flank is the rings whose top lies between 20 % and 80 % of the
// heap's height.
void measure_heap(const std::vector<Vec3>& position_m, const std::vector<double>& radius_m, double axis_x, double axis_y,
                  double floor_m, double ring_m, HeapResult& result);

}  // namespace demcal
