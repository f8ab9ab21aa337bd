#pragma once
// Entry points of the DEM engine. Every function takes (const Model&, State&): the Model is never
// changed. Units SI throughout. Nothing here knows about files, TOML or databases.
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "model.hpp"
#include "rng.hpp"
#include "clump_shape.hpp"
#include "state.hpp"

namespace demcal {

// ---- sizes and packing (packing.cpp) ----
struct SizeDistribution {
  double diameter_m = 0.1;           // coarse (or only) fraction: uniform in D (1 +- spread)
  double spread = 0.0;
  double fine_diameter_m = 0.0;      // binary mixture: fine fraction, uniform in Df (1 +- fine_spread)
  double fine_spread = 0.0;
  double fine_mass_fraction = 0.0;   // 0 = single fraction
  // A grading instead of the uniform range: sieve diameters (m, ascending) and the mass fraction
  // passing each (non-decreasing, 0 at the first, 1 at the last), the mass spread evenly in log D
  // between sieves (straight lines on a semi-log grading chart). Empty: the uniform range.
  std::vector<std::pair<double, double>> grading;
};

// How many of n grains are fine, so that the fine share of the expected mass is fine_mass_fraction.
size_t fine_count(const SizeDistribution& dist, size_t n);
// Radii of n grains: fine ones first, each fraction uniform in its diameter range; or, with a
// grading, n grains whose sizes follow it by mass (each drawn by mass, kept with probability
// (D_min / D)^3: grains by number).
std::vector<double> sample_radii(const SizeDistribution& dist, size_t n, Rng& rng);

// A loose non-overlapping random cloud in a box [0, box_m) sized to the given solid fraction, like
// YADE's makeCloud: a cube, or a square prism height_ratio times as tall as it is wide (a triaxial
// cell of a cylinder's aspect). Throws std::runtime_error when a sphere cannot be placed.
struct Cloud {
  std::vector<double> radius_m;
  std::vector<Vec3> centre_m;
  Vec3 box_m;  // the walls first close on this box
};
Cloud random_cloud(std::vector<double> radii, double solid_fraction, Rng& rng, double height_ratio = 1.0);

// Indices of the centres in the order of a Morton (Z-order) curve over cubic cells of cell_m from
// origin_m (10 bits per axis): spheres that touch sit near each other in memory.
std::vector<size_t> morton_order(const std::vector<Vec3>& centres_m, Vec3 origin_m, double cell_m);

// A State holding the cloud inside six fixed walls on the cube's faces, particles sorted by cell
// so that neighbours sit near each other in memory.
State make_state(const Model& model, const Cloud& cloud);

// The same with every sphere of the cloud replaced by a clump of the template, of equal volume
// (its union volume) and a random orientation, centred where the sphere was (McDowell & Li's
// method). Members are spheres in the particle arrays; solid volume is the sum of union volumes.
// orientations: one per cloud sphere, or null to draw them from orientation_rng.
State make_clump_state(const Model& model, const Cloud& cloud, const ClumpLibrary& library,
                       const std::vector<uint32_t>& template_of, Rng& orientation_rng,
                       const std::vector<Quaternion>* orientations = nullptr);
// template_of: per cloud sphere, its template in the library. With one template:
inline State make_clump_state(const Model& model, const Cloud& cloud, const ClumpTemplate& shape,
                              const ClumpMassProperties& properties, Rng& orientation_rng,
                              const std::vector<Quaternion>* orientations = nullptr) {
  return make_clump_state(model, cloud, ClumpLibrary{{shape}, {properties}}, std::vector<uint32_t>(cloud.radius_m.size(), 0),
                          orientation_rng, orientations);
}

// Random sequential insertion of grains into a box [0, box]: spheres of the given radii, or (with
// a template) clumps of those equal-volume radii, each at a uniform random position and
// orientation, kept when none of its spheres leaves the box or overlaps a placed sphere (direct
// insertion: no two grains overlap, however far a clump reaches beyond its equal-volume sphere).
// Throws std::runtime_error when a grain finds no room in 20000 tries.
struct BoxCloud {
  std::vector<double> radius_m;  // equal-volume radius of each grain, in placement order
  std::vector<Vec3> centre_m;    // sphere centre or clump centroid
  std::vector<Quaternion> orientation;
  std::vector<uint32_t> template_of;  // clumps: each grain's template in the library
  Vec3 box_m;
};
// library null: spheres; else grain k of `radii` is a clump of template (*template_of)[k].
BoxCloud random_box_cloud(const std::vector<double>& radii, Vec3 box_m, const ClumpLibrary* library,
                          const std::vector<uint32_t>* template_of, Rng& rng);

// Random sequential addition into the voids of a State (fines into a compressed skeleton): each
// sphere of `radii` in turn at a uniform random position in the region (clipped to the walls, the
// sphere inside them), kept when it overlaps no sphere of the State and none placed before it.
// Returns the centres placed, in order; fewer than radii.size() when a sphere found no room in
// max_tries (jammed). The State is not changed.
std::vector<Vec3> place_in_voids(const State& state, const std::vector<double>& radii, Vec3 region_lo_m, Vec3 region_hi_m,
                                 Rng& rng, int max_tries);

// The law's critical time-step estimate (ContactLawInfo) for the smallest of the radii: for the
// linear law YADE's PWaveTimeStep, min R sqrt(rho / E).
double critical_time_step(const ContactLaw& law, const std::vector<double>& radii, double density_kg_m3);
// The same for the bonded asperities of a State, with the bond's stiffness added to the contact's
// (bonds.cpp); infinity without bonds.
double bond_time_step(const Model& model, const State& state);

// ---- one time step (step.cpp) ----
// Stages: neighbour update (when stale), contact forces (of the Model's law), bond forces, wall
// control, integration, wall motion.
// with_stats fills State::stats (contact counts and mean force) for measurements.
void step(const Model& model, State& state, bool with_stats);

// Stage functions, exposed for tests.
void build_neighbors(const Model& model, State& state);
// The threaded force stage's rows are cut into `blocks` blocks, block b starting at this row.
inline size_t row_block_begin(size_t particles, int b, int blocks) {
  return particles * static_cast<size_t>(b) / static_cast<size_t>(blocks);
}
// The gather lists and buffers of the threaded force stage (NeighborList, forces.cpp) for the list
// as it stands, cut into `blocks` row blocks; build_neighbors makes them when Model::threads > 1.
void build_gather_lists(NeighborList& list, size_t particles, int blocks);
// Contact forces of particle pairs and walls (without bonds: add_bond_forces is its own stage).
void compute_forces(const Model& model, State& state, bool with_stats);
// The same, and each free sphere (not a clump member) also advanced by its integration step as
// soon as its force is complete: a half list's row i is the last to add to sphere i, so its data
// are still in cache (threaded, a gathered sphere waits for its pair shares). Returns the spheres'
// largest squared move since the last list build. Only valid when nothing between the force and
// integration stages changes the spheres' forces (no bonds); integrate_clumps does the clumps.
double compute_forces_and_advance(const Model& model, State& state, bool with_stats);
// Every touching contact as the force stage sees the State now (for fabric and stress measures,
// fabric.hpp): each listed pair that overlaps, with its normal force and the force on j (normal
// plus the stored tangential spring, capped at the current friction), and each wall contact with
// its point on the plane. Changes nothing: no spring is advanced (a zero time increment).
struct PairContact {
  uint32_t i, j;
  Vec3 normal;           // unit, from i to j
  double normal_force_n; // >= 0
  Vec3 force_on_j_n;     // normal plus tangential; i gets the opposite
};
struct WallContactForce {
  uint32_t i;
  int wall;                   // 0..5 (Walls), or 6 + b for Walls::blocks[b]
  Vec3 point_m;               // on the wall plane
  Vec3 force_on_particle_n;
};
struct ContactList {
  std::vector<PairContact> pairs;
  std::vector<WallContactForce> walls;
};
ContactList list_contacts(const Model& model, const State& state);
// Adds the parallel bonds' forces and moments; breaks bonds past their strength (bonds.cpp).
void add_bond_forces(const Model& model, State& state);
void control_walls(const Model& model, State& state);
// Returns the largest squared displacement of a particle since the last neighbour build.
double integrate_particles(const Model& model, State& state);
// The clumps' part of it (integrate_particles does the free spheres, then this).
double integrate_clumps(const Model& model, State& state);
void move_walls(const Model& model, State& state);

// ---- checks (step.cpp) ----
// Empty when the state is sound; otherwise why not (non-finite values, a particle outside walls).
std::string check_state(const State& state);

// ---- measurements (measure.cpp) ----
// YADE's unbalancedForce(): mean |resultant force| on particles / mean contact force.
// Needs the stats of the last force stage (step with with_stats = true).
double unbalanced_force_ratio(const State& state);
// Mean particle-particle contacts per particle, 2 Nc / N (wall contacts not counted).
double coordination_number(const State& state);
double void_ratio(const State& state);
double kinetic_energy_j(const State& state);
double translational_kinetic_energy_j(const State& state);  // the same without rotation
Vec3 total_momentum(const State& state);
// About the origin: spins and orbital parts of free spheres and clumps.
Vec3 total_angular_momentum(const State& state);

// Per-stage wall time, for benchmarks and profiling.
// Without bonds "forces" includes the free spheres' integration (compute_forces_and_advance);
// "integrate" is then the clumps and the walls' motion.
struct StageSeconds {
  double neighbors = 0, forces = 0, bonds = 0, walls = 0, integrate = 0;
};
StageSeconds& stage_seconds();

}  // namespace demcal
