// Analytic contact cases: normal force, energy over a collision, the Coulomb cap, wall stiffness.
#include <gtest/gtest.h>

#include "contact_linear.hpp"
#include "helpers.hpp"

using namespace demcal;
using namespace demcal::testing;

TEST(Contact, NormalForceIsKnTimesOverlap) {
  Model m = plain_model(15e6);
  const double r1 = 0.05, r2 = 0.04, overlap = 1e-4;
  State s = manual_state(m, {r1, r2}, {{0.5, 0.5, 0.5}, {0.5 + r1 + r2 - overlap, 0.5, 0.5}}, 0, 1);
  compute_forces(m, s, true);
  const double kn = 2 * 15e6 * r1 * r2 / (r1 + r2);
  EXPECT_NEAR(s.force_n[0].x, -kn * overlap, 1e-9 * kn * overlap);
  EXPECT_NEAR(s.force_n[1].x, kn * overlap, 1e-9 * kn * overlap);
  EXPECT_EQ(s.force_n[0].y, 0.0);
  EXPECT_EQ(s.stats.contacts_pp, 1);
}

TEST(Contact, NoForceWithoutOverlap) {
  Model m = plain_model();
  State s = manual_state(m, {0.05, 0.05}, {{0.5, 0.5, 0.5}, {0.6001, 0.5, 0.5}}, 0, 1);
  compute_forces(m, s, true);
  EXPECT_EQ(norm(s.force_n[0]), 0.0);
  EXPECT_EQ(s.stats.contacts_pp, 0);
}

// Head-on collision without damping: a linear spring is conservative, so the kinetic energy after
// the collision equals the energy before, up to the time discretisation of entering and leaving
// the contact (first order in dt), which we check shrinks as dt does.
double collision_energy_error(double dt_factor) {
  Model m = plain_model(15e6);
  const double r = 0.05;
  State s = manual_state(m, {r, r}, {{0.4, 0.5, 0.5}, {0.5 + 1e-4, 0.5, 0.5}}, -10, 10);
  const double mass = 1.0 / s.inv_mass[0];
  const double kn = 2 * 15e6 * r * r / (2 * r);
  m.dt_s = dt_factor * std::sqrt(mass / kn);
  s.velocity_m_s[0] = {0.1, 0, 0};
  s.velocity_m_s[1] = {-0.1, 0, 0};
  const double e_before = kinetic_energy_j(s);
  bool touched = false;
  for (int k = 0; k < 1000000; ++k) {
    step(m, s, true);
    if (s.stats.contacts_pp > 0) touched = true;
    if (touched && s.stats.contacts_pp == 0 && norm(s.position_m[1] - s.position_m[0]) > 2 * r + 1e-3) break;
  }
  EXPECT_TRUE(touched);
  EXPECT_LT(s.velocity_m_s[0].x, 0.0);  // it bounced
  return std::abs(kinetic_energy_j(s) - e_before) / e_before;
}

TEST(Contact, CollisionConservesEnergyWithoutDamping) {
  const double coarse = collision_energy_error(0.25);  // about the default time step
  const double fine = collision_energy_error(0.025);
  EXPECT_LT(coarse, 2e-2);
  EXPECT_LT(fine, 2e-3);
  EXPECT_LT(fine, coarse);
}

TEST(Contact, CoulombCapsTheShearForce) {
  Model m = plain_model(15e6, 0.5);
  const double r = 0.05, overlap = 2e-4;
  State s = manual_state(m, {r, r}, {{0.5, 0.5, 0.5}, {0.5 + 2 * r - overlap, 0.5, 0.5}}, 0, 1);
  s.friction_tan = std::tan(30.0 * kPi / 180.0);
  s.velocity_m_s[1] = {0, 0.01, 0};  // j slides along +y, positions held fixed
  const double kn = 15e6 * r, ks = 0.5 * kn, fn = kn * overlap;
  compute_forces(m, s, false);
  // One increment of the tangential spring: ks * v * dt, dragging i along +y.
  EXPECT_NEAR(s.force_n[0].y, ks * 0.01 * m.dt_s, 1e-12 * ks);
  for (int k = 0; k < 100000; ++k) compute_forces(m, s, false);
  EXPECT_NEAR(s.force_n[0].y, fn * s.friction_tan, 1e-9 * fn);
  EXPECT_NEAR(s.force_n[0].x, -fn, 1e-9 * fn);
  // Shear force and torque: the torque on i is (r - overlap/2) n x F.
  EXPECT_NEAR(s.torque_nm[0].z, (r - overlap / 2) * fn * s.friction_tan, 1e-9 * fn * r);
  // A lower friction angle caps the stored spring at once.
  s.friction_tan = std::tan(10.0 * kPi / 180.0);
  compute_forces(m, s, false);
  EXPECT_NEAR(s.force_n[0].y, fn * s.friction_tan, 1e-9 * fn);
}

TEST(Contact, ShearHistoryStaysOnTheContactPlane) {
  Vec3 shear{0, 1, 0};
  const Vec3 n = (1.0 / std::sqrt(2.0)) * Vec3{1, 1, 0};
  rotate_shear_to_plane(shear, n, Vec3{}, Vec3{}, 1e-3);
  EXPECT_NEAR(dot(shear, n), 0.0, 1e-15);
  // A small turn of the normal (1e-5 rad, a large one per step) keeps the magnitude to second order.
  Vec3 s2{0, 1, 0};
  const double a = 1e-5;
  rotate_shear_to_plane(s2, Vec3{std::cos(a), std::sin(a), 0}, Vec3{}, Vec3{}, 1e-3);
  EXPECT_NEAR(dot(s2, Vec3{std::cos(a), std::sin(a), 0}), 0.0, 1e-15);
  EXPECT_NEAR(norm(s2), 1.0, 1e-9);
  // Spin about the normal turns the spring with the pair: angle 0.5 dt n.(wi + wj).
  Vec3 s3{0, 1, 0};
  rotate_shear_to_plane(s3, Vec3{1, 0, 0}, Vec3{1e-3, 0, 0}, Vec3{1e-3, 0, 0}, 1.0);
  EXPECT_NEAR(s3.z, 1e-3, 1e-12);
}

TEST(Contact, WallStiffnessIsYoungTimesRadius) {
  Model m = plain_model(15e6);
  const double r = 0.05, overlap = 3e-4;
  State s = manual_state(m, {r}, {{r - overlap, 0.5, 0.5}}, 0, 1);
  compute_forces(m, s, true);
  EXPECT_NEAR(s.walls.contact_stiffness[0], 15e6 * r, 1e-6);
  EXPECT_NEAR(s.walls.force_n[0], 15e6 * r * overlap, 1e-9);
  EXPECT_NEAR(s.force_n[0].x, 15e6 * r * overlap, 1e-9);
  EXPECT_EQ(s.walls.force_n[1], 0.0);
  EXPECT_EQ(s.stats.contacts_pw, 1);
}
