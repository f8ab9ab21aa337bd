// Rigid-body rotation (engine/rigid_rotation.hpp), the integrator clumps will use: a free body
// conserves its angular momentum and energy, a symmetric top precesses at the analytic rate, and a
// torque changes the angular momentum by torque x time.
#include <gtest/gtest.h>

#include <cmath>

#include "rigid_rotation.hpp"
#include "vec3.hpp"

using namespace demcal;

TEST(RigidRotation, FrameChangesRoundTrip) {
  const Quaternion q = normalized({0.3, -0.5, 0.7, 0.2});
  const Vec3 v{1.5, -2, 0.25};
  const Vec3 back = to_body(q, to_world(q, v));
  EXPECT_NEAR(back.x, v.x, 1e-14);
  EXPECT_NEAR(back.y, v.y, 1e-14);
  EXPECT_NEAR(back.z, v.z, 1e-14);
  EXPECT_NEAR(norm(to_world(q, v)), norm(v), 1e-14);
}

// An asymmetric body spinning near its intermediate axis tumbles (the tennis-racket instability),
// which exercises every axis; its world angular momentum is constant to round-off and its energy
// oscillates at O(dt^2) without drifting.
TEST(RigidRotation, FreeBodyConservesAngularMomentumAndEnergy) {
  RigidRotation b;
  b.inertia = {1.0, 2.0, 3.0};
  b.orientation = normalized({0.9, 0.1, -0.3, 0.2});
  b.momentum_body = {0.05, 4.0, 0.05};
  const Vec3 l0 = b.momentum_world();
  const double e0 = b.kinetic_energy();
  const double dt = 1e-3;  // about 0.002 rad per step
  double max_de = 0, flip_seen = 0;
  for (int k = 0; k < 200000; ++k) {
    advance_rotation(b, {}, dt);
    max_de = std::max(max_de, std::abs(b.kinetic_energy() - e0) / e0);
    flip_seen = std::min(flip_seen, b.momentum_body.y);
  }
  const Vec3 l1 = b.momentum_world();
  EXPECT_NEAR(l1.x, l0.x, 1e-10 * norm(l0));
  EXPECT_NEAR(l1.y, l0.y, 1e-10 * norm(l0));
  EXPECT_NEAR(l1.z, l0.z, 1e-10 * norm(l0));
  EXPECT_LT(max_de, 1e-5);
  EXPECT_LT(flip_seen, -3.0) << "the body never tumbled: the test did not exercise the unstable axis";
}

// Torque-free symmetric top (I1 = I2): the body-frame angular momentum turns about axis 3 at
// Omega = (I3 - I1) / I1 * omega3.
TEST(RigidRotation, SymmetricTopPrecessesAtTheAnalyticRate) {
  RigidRotation b;
  b.inertia = {1.0, 1.0, 2.5};
  b.momentum_body = {0.3, 0.0, 5.0};
  const double omega3 = 5.0 / 2.5, rate = (2.5 - 1.0) / 1.0 * omega3;
  const double dt = 1e-3, t = 2.0;
  for (int k = 0; k < static_cast<int>(std::lround(t / dt)); ++k) advance_rotation(b, {}, dt);
  const double angle = std::atan2(b.momentum_body.y, b.momentum_body.x);
  // Euler's equations dL/dt = L x omega in the body frame: L turns by +rate t about axis 3.
  EXPECT_NEAR(std::remainder(angle - rate * t, 2 * kPi), 0.0, 1e-5);
  EXPECT_NEAR(b.momentum_body.z, 5.0, 1e-7);  // the splitting keeps it to O(dt^2)
}

TEST(RigidRotation, TorqueChangesMomentumByTorqueTimesTime) {
  RigidRotation b;
  b.inertia = {2.0, 3.0, 4.0};
  b.orientation = normalized({0.7, 0.2, 0.1, -0.4});
  const Vec3 torque{0.5, -1.0, 2.0};
  const double dt = 1e-3;
  for (int k = 0; k < 1000; ++k) advance_rotation(b, torque, dt);
  const Vec3 l = b.momentum_world();
  EXPECT_NEAR(l.x, 0.5, 1e-10);
  EXPECT_NEAR(l.y, -1.0, 1e-10);
  EXPECT_NEAR(l.z, 2.0, 1e-10);
}
