// Momentum balance, neighbour lists and contact history, servo convergence on an analytic spring.
#include <gtest/gtest.h>

#include <set>

#include "helpers.hpp"

using namespace demcal;
using namespace demcal::testing;

namespace {
State random_gas(Model& m, size_t n, uint64_t seed, double solid_fraction) {
  Rng sizes(seed, RngStream::sizes);
  SizeDistribution d;
  d.diameter_m = 0.1;
  d.spread = 0.2;
  auto radii = sample_radii(d, n, sizes);
  m.dt_s = 0.5 * critical_time_step(m.law, radii, m.density_kg_m3);
  m.skin_m = 0.01;
  Rng cloud_rng(seed, RngStream::cloud);
  State s = make_state(m, random_cloud(radii, solid_fraction, cloud_rng));
  Rng v(seed, RngStream::shuffle);
  for (auto& vel : s.velocity_m_s) vel = {v.uniform(-1, 1), v.uniform(-1, 1), v.uniform(-1, 1)};
  for (auto& w : s.angular_velocity) w = {v.uniform(-5, 5), v.uniform(-5, 5), v.uniform(-5, 5)};
  return s;
}
}  // namespace

TEST(Dynamics, MomentumChangeEqualsWallImpulse) {
  Model m = plain_model(15e6, 0.5, 0.0);
  State s = random_gas(m, 300, 7, 0.35);
  s.friction_tan = std::tan(30 * kPi / 180);
  const Vec3 p0 = total_momentum(s);
  Vec3 wall_impulse{};
  double scale = 0;
  long pp_contacts = 0;
  for (int k = 0; k < 3000; ++k) {
    step(m, s, true);
    pp_contacts += s.stats.contacts_pp;
    for (int a = 0; a < 3; ++a) wall_impulse[a] += m.dt_s * (s.walls.force_n[2 * a] - s.walls.force_n[2 * a + 1]);
  }
  for (size_t i = 0; i < s.size(); ++i) scale += norm(s.velocity_m_s[i]) / s.inv_mass[i];
  EXPECT_GT(pp_contacts, 1000);  // there were collisions to balance
  const Vec3 dp = total_momentum(s) - p0;
  for (int a = 0; a < 3; ++a) EXPECT_NEAR(dp[a], wall_impulse[a], 1e-11 * scale) << "axis " << a;
}

TEST(Dynamics, NeighbourListHoldsEveryClosePair) {
  Model m = plain_model(15e6);
  State s = random_gas(m, 400, 3, 0.3);
  m.skin_m = 0.05;  // a wide skin, so that many listed pairs are not touching
  build_neighbors(m, s);
  std::set<std::pair<uint32_t, uint32_t>> listed;
  const auto& nl = s.neighbors;
  for (uint32_t i = 0; i < s.size(); ++i)
    for (uint32_t k = nl.row_start[i]; k < nl.row_start[i + 1]; ++k) listed.insert({i, nl.partner[k]});
  size_t expected = 0;
  for (uint32_t i = 0; i < s.size(); ++i)
    for (uint32_t j = i + 1; j < s.size(); ++j) {
      const double reach = s.radius_m[i] + s.radius_m[j] + m.skin_m;
      const bool close = norm2(s.position_m[j] - s.position_m[i]) < reach * reach;
      expected += close;
      if (close) {
        EXPECT_TRUE(listed.count({i, j})) << i << " " << j;
      }
    }
  EXPECT_EQ(listed.size(), expected);
}

TEST(Dynamics, ContactHistorySurvivesRebuilds) {
  Model m = plain_model(15e6, 0.5);
  const double r = 0.05;
  State s = manual_state(m, {r, r, r}, {{0.3, 0.5, 0.5}, {0.3 + 2 * r - 1e-4, 0.5, 0.5}, {0.8, 0.5, 0.5}}, 0, 1);
  s.friction_tan = 1.0;
  s.velocity_m_s[1] = {0, 0.01, 0};
  compute_forces(m, s, false);
  const Vec3 before = s.neighbors.shear_force_n[0];
  ASSERT_GT(norm(before), 0.0);
  build_neighbors(m, s);
  build_neighbors(m, s);
  EXPECT_EQ(s.neighbors.partner[0], 1u);
  EXPECT_EQ(norm(s.neighbors.shear_force_n[0] - before), 0.0);
}

// A servo wall pressing on one immovable sphere: the wall must settle where the contact force
// equals sigma A, i.e. at overlap sigma A / (E R).
TEST(Dynamics, ServoConvergesToTargetStress) {
  Model m = plain_model(15e6);
  const double r = 0.05;
  State s = manual_state(m, {r}, {{0.5, 0.5, 0.5}}, 0.4, 0.6);
  s.inv_mass[0] = 0;  // immovable
  s.inv_inertia[0] = 0;
  s.walls.position_m[5] = 0.62;
  s.walls.mode[5] = WallMode::stress_servo;
  const double area = s.walls.area(5);
  s.walls.target_stress_pa[5] = 1e5;
  m.dt_s = 1e-5;
  for (int k = 0; k < 20000; ++k) step(m, s, false);
  const double target_force = 1e5 * area;
  EXPECT_NEAR(s.walls.force_n[5], target_force, 1e-3 * target_force);
  EXPECT_NEAR(s.walls.position_m[5], 0.55 - target_force / (15e6 * r), 1e-3 * target_force / (15e6 * r));
}

TEST(Dynamics, VelocityWallMovesAtItsPrescribedSpeed) {
  Model m = plain_model(15e6);
  State s = manual_state(m, {0.05}, {{0.5, 0.5, 0.5}}, 0.0, 1.0);
  s.walls.mode[1] = WallMode::velocity;
  s.walls.prescribed_speed_m_s[1] = 0.2;  // inward, i.e. towards -x for the high x wall
  for (int k = 0; k < 1000; ++k) step(m, s, false);
  EXPECT_NEAR(s.walls.position_m[1], 1.0 - 0.2 * 1000 * m.dt_s, 1e-12);
  EXPECT_EQ(s.walls.position_m[0], 0.0);
}

// The per-sphere field list (state.hpp) grows every array together, optional ones included.
TEST(ParticleFields, AddSphereAndResizeKeepEveryArrayTheStatesSize) {
  State s;
  s.add_sphere(0.1, 2.0, 3.0, {1, 2, 3});
  s.clump_of.assign(1, 0);
  s.add_sphere(0.2, 0.0, 0.0, {4, 5, 6});
  s.resize_particles(5);
#define DEMCAL_CHECK_FIELD(type, name) EXPECT_EQ(s.name.size(), 5u) << #name;
  DEMCAL_PARTICLE_FIELDS(DEMCAL_CHECK_FIELD)
#undef DEMCAL_CHECK_FIELD
  EXPECT_EQ(s.clump_of.size(), 5u);
  EXPECT_TRUE(s.wall_free.empty());  // not in use: stays empty
  EXPECT_EQ(s.clump_of[1], -1);
  EXPECT_EQ(s.radius_m[1], 0.2);
  EXPECT_EQ(s.position_m[1].y, 5.0);
  EXPECT_EQ(norm(s.velocity_m_s[1]) + norm(s.force_n[4]), 0.0);
}
