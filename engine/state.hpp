#pragma once
// The per-run State: particle arrays (structure of arrays), walls, contact history, clock.
// A replica is a fresh State over a shared Model.
#include <array>
#include <cstdint>
#include <vector>

#include "rigid_rotation.hpp"
#include "vec3.hpp"
#include "wall_blocks.hpp"

namespace demcal {

// Wall w in 0..5: axis w/2 (0 x, 1 y, 2 z), side w%2 (0: the low wall, inward normal +axis;
// 1: the high wall, inward normal -axis). Walls are rigid frictionless planes.
// fixed: does not move; stress_servo: held at target_stress_pa; strain_rate: the axis' two walls
// approach each other at a true strain rate; velocity: moves inward at prescribed_speed_m_s.
enum class WallMode { fixed, stress_servo, strain_rate, velocity };

struct Walls {
  std::array<double, 6> position_m{};          // plane coordinate along its axis
  std::array<double, 6> inward_speed_m_s{};    // velocity along the inward normal
  std::array<WallMode, 6> mode{};
  std::array<double, 6> target_stress_pa{};    // for stress_servo
  double axial_strain_rate_per_s = 0;          // for strain_rate walls: true strain rate, each wall at 0.5 rate L
  std::array<double, 6> prescribed_speed_m_s{}; // for velocity walls, along the inward normal
  // Measured each step by the force stage:
  std::array<double, 6> force_n{};             // normal force the particles exert on the wall
  std::array<double, 6> contact_stiffness{};   // sum of kn of the wall's contacts, this step
  // Servo memory:
  std::array<double, 6> stiffness_used{};      // the stiffness the servo divides by (updated every few steps)
  std::array<double, 6> previous_translation{};
  // Where the cell is not the planes' cuboid (a shear box's split sides are blocks, and its x planes
  // stand far outside them), the area a wall loads: its stress and servo use it when > 0.
  std::array<double, 6> loaded_area_m2{};
  // Rigid cuboid walls besides the planes (wall_blocks.hpp); empty for the triaxial cell.
  std::vector<WallBlock> blocks;

  double length(int axis) const { return position_m[2 * axis + 1] - position_m[2 * axis]; }
  double volume() const { return length(0) * length(1) * length(2); }
  // Area of wall w: the product of the other two box lengths, unless loaded_area_m2 says otherwise.
  double area(int w) const {
    if (loaded_area_m2[w] > 0) return loaded_area_m2[w];
    int a = w / 2;
    return length((a + 1) % 3) * length((a + 2) % 3);
  }
  double stress_pa(int w) const { return force_n[w] / area(w); }
};

// A buffered pair's force on i and torque on j, as the threaded force stage keeps them (forces.cpp).
struct PairShare {
  Vec3 force_on_i_n;
  Vec3 torque_j_nm;
};

// A sphere that touches a wall in the threaded force stage, at the position it had there (the
// stage's serial wall sums come after the spheres have moved; forces.cpp).
struct WallToucher {
  uint32_t i;
  Vec3 position_m;
};

// Half neighbour list (j > i) in CSR form, with the tangential force history of each pair.
// History is carried over on rebuilds by matching pairs, so a contact keeps its spring.
struct NeighborList {
  std::vector<uint32_t> row_start;   // n + 1 entries
  std::vector<uint32_t> partner;     // j of each pair, ascending within a row
  std::vector<Vec3> shear_force_n;   // tangential force of each pair (zero when not touching)
  std::vector<Vec3> rolling_moment_nm;  // rolling moment on i of each pair; empty without rolling resistance
  std::vector<Vec3> position_at_build;
  long builds = 0;
  // For the threaded force stage (forces.cpp), rebuilt with the list, for its rows cut into
  // gather_blocks blocks: the particles that a row of an earlier block lists ("gathered": they
  // take their pair forces from buffers, every other particle by direct scatter), and for each
  // gathered particle the pair slots that list it, in ascending slot order (CSR). Empty on one thread.
  int gather_blocks = 0;
  std::vector<uint32_t> gathered;        // ascending particle indices
  std::vector<uint32_t> incoming_start;  // gathered.size() + 1 entries, into incoming_pair
  std::vector<uint32_t> incoming_pair;   // pair slots
  std::vector<uint32_t> share_of_pair;   // per pair slot: its entry in incoming_pair, or kNoShare
  static constexpr uint32_t kNoShare = 0xffffffffu;
  // Force-stage scratch, written by the row's owner only: per pair slot whether it touches this
  // step and its normal force (for the statistics); per incoming entry the buffered pair's share.
  std::vector<uint8_t> pair_touching;
  std::vector<double> pair_normal_force_n;
  std::vector<PairShare> pair_share;
  std::vector<std::vector<WallToucher>> block_wall_touchers;  // per row block, in row order
};

struct StepStats {
  // Filled by the force stage when asked (they cost a square root per contact).
  double sum_contact_force_n = 0;
  long contacts_pp = 0;  // particle-particle contacts with overlap > 0
  long contacts_pw = 0;  // particle-wall contacts
};

// Rigid clumps: their member spheres stay in the particle arrays (so contacts, walls and
// neighbour lists are unchanged), but are moved with their clump rather than integrated one by one.
struct Clumps {
  std::vector<uint32_t> member_start;     // CSR over clumps, size clumps + 1
  std::vector<uint32_t> member;           // sphere indices
  std::vector<Vec3> member_offset_body;   // per member: its centre relative to the clump's centroid, body frame
  std::vector<Vec3> position_m;           // centroid
  std::vector<Vec3> velocity_m_s;
  std::vector<RigidRotation> rotation;    // orientation, body-frame angular momentum, principal inertia
  std::vector<double> inv_mass;
  size_t size() const { return position_m.size(); }
};

// One parallel bond's carried force and moment (contact_bond.hpp), on the host side.
struct BondState {
  double normal_force_n = 0;  // tension positive
  Vec3 shear_force_n;         // on i, in the contact plane
  double twist_moment_nm = 0; // about n, on i
  Vec3 bending_moment_nm;     // on i, in the contact plane
  bool broken = false;
};

// Breakable asperities: an asperity is a free sphere bonded to a member sphere of its
// clump (its host). While the bond holds, the pair also has the ordinary linear contact, which acts
// in compression only (PFC's parallel bond); once broken, the asperity is a free particle.
struct Bonds {
  std::vector<uint32_t> host;      // sphere i of each bond (a clump member)
  std::vector<uint32_t> asperity;  // sphere j (a free sphere)
  std::vector<double> rest_distance_m;  // centre distance at which the bond carries no normal force
  std::vector<BondState> state;
  long broken = 0;
  size_t size() const { return host.size(); }
  double broken_fraction() const { return host.empty() ? 0.0 : static_cast<double>(broken) / static_cast<double>(host.size()); }
};

// Every per-sphere array of State, declared once (MuJoCo's mjxmacro.h is the model): X(type, name)
// with the unit in the name. The list declares the members and drives add_sphere and
// resize_particles, so a new per-sphere field is one line here. Each is its own array (structure of
// arrays).
//   radius_m; inv_mass 1/kg (0 for a fixed sphere: no motion, no gravity, no energy);
//   inv_inertia 1/(kg m^2) (spheres: I = 2/5 m r^2); position_m; velocity_m_s; angular_velocity rad/s;
//   force_n, torque_nm: the totals of the last force stage (before damping).
#define DEMCAL_PARTICLE_FIELDS(X) \
  X(double, radius_m)             \
  X(double, inv_mass)             \
  X(double, inv_inertia)          \
  X(Vec3, position_m)             \
  X(Vec3, velocity_m_s)           \
  X(Vec3, angular_velocity)       \
  X(Vec3, force_n)                \
  X(Vec3, torque_nm)

// A sphere's mass properties from its radius and density (a clump member's are unused: its clump
// carries the mass).
struct SphereMass {
  double volume_m3, inv_mass, inv_inertia;
};
inline SphereMass sphere_mass(double radius_m, double density_kg_m3) {
  const double volume = 4.0 / 3.0 * kPi * radius_m * radius_m * radius_m;
  const double mass = density_kg_m3 * volume;
  return {volume, 1.0 / mass, 1.0 / (0.4 * mass * radius_m * radius_m)};
}

struct State {
#define DEMCAL_DECLARE_PARTICLE_FIELD(type, name) std::vector<type> name;
  DEMCAL_PARTICLE_FIELDS(DEMCAL_DECLARE_PARTICLE_FIELD)
#undef DEMCAL_DECLARE_PARTICLE_FIELD
  // Optional per-sphere arrays: empty when unused, else of length n.
  std::vector<int32_t> clump_of;       // per sphere: its clump, or -1; empty when there are no clumps
  std::vector<char> wall_free;         // per sphere: 1 = meets no wall (a heap's carpet); empty: all meet walls
  std::vector<uint8_t> material_class; // per sphere: 0 = Model::law, c = Model::extra_materials[c - 1]; empty: all 0
  // Six per sphere (6 i + w): the rolling moment on i at wall w's contact, when the law turns one
  // there (ContactLaw::rolling_at_walls; sized by the force stage); empty otherwise.
  std::vector<Vec3> wall_rolling_moment_nm;
  Clumps clumps;
  Bonds bonds;

  Walls walls;
  NeighborList neighbors;
  double rolling_friction = 0;  // particle-particle rolling limit eta (contact_rolling.hpp); switched like friction
  double friction_tan = 0;  // particle-particle tan(phi); the protocol switches phi_iso -> phi_shr
  StepStats stats;

  long step = 0;
  double time_s = 0;
  double solid_volume_m3 = 0;

  size_t size() const { return radius_m.size(); }

  // Appends a sphere at rest (zero velocity, force and torque; -1 / 0 in the optional arrays that
  // are in use) and returns its index.
  size_t add_sphere(double radius, double inverse_mass, double inverse_inertia, Vec3 position) {
    const size_t i = size();
#define DEMCAL_GROW_PARTICLE_FIELD(type, name) name.emplace_back();
    DEMCAL_PARTICLE_FIELDS(DEMCAL_GROW_PARTICLE_FIELD)
#undef DEMCAL_GROW_PARTICLE_FIELD
    radius_m[i] = radius, inv_mass[i] = inverse_mass, inv_inertia[i] = inverse_inertia, position_m[i] = position;
    if (!clump_of.empty()) clump_of.push_back(-1);
    if (!wall_free.empty()) wall_free.push_back(0);
    if (!material_class.empty()) material_class.push_back(0);
    if (!wall_rolling_moment_nm.empty()) wall_rolling_moment_nm.resize(6 * size());
    return i;
  }
  // Every per-sphere array to n entries (new ones zero).
  void resize_particles(size_t n) {
#define DEMCAL_RESIZE_PARTICLE_FIELD(type, name) name.resize(n);
    DEMCAL_PARTICLE_FIELDS(DEMCAL_RESIZE_PARTICLE_FIELD)
#undef DEMCAL_RESIZE_PARTICLE_FIELD
    if (!clump_of.empty()) clump_of.resize(n, -1);
    if (!wall_free.empty()) wall_free.resize(n, 0);
    if (!material_class.empty()) material_class.resize(n, 0);
    if (!wall_rolling_moment_nm.empty()) wall_rolling_moment_nm.resize(6 * n);
  }
};

}  // namespace demcal
