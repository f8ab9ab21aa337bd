#pragma once
// Rotation of a rigid body with principal moments I1, I2, I3 (the clumps): the
// orientation is a unit quaternion (body -> world), the state variable is the angular momentum
// in the body frame. Free rotation is advanced by the NO_SQUISH splitting of Miller et al.
// (J. Chem. Phys. 116, 8649, 2002): rotations about the body axes 3, 2, 1, 2, 3 by half, half,
// whole, half, half steps, each exact for its axis. It is symplectic and time-reversible, keeps
// |L| exactly and the kinetic energy to O(dt^2) without drift, where integrating omega directly
// (as for spheres) would not. Torques enter as a kick of the body-frame angular momentum.
#include <algorithm>
#include <cmath>

#include "rng.hpp"
#include "vec3.hpp"

namespace demcal {

struct Quaternion {
  double w = 1, x = 0, y = 0, z = 0;
};

inline Quaternion operator*(Quaternion a, Quaternion b) {
  return {a.w * b.w - a.x * b.x - a.y * b.y - a.z * b.z, a.w * b.x + a.x * b.w + a.y * b.z - a.z * b.y,
          a.w * b.y - a.x * b.z + a.y * b.w + a.z * b.x, a.w * b.z + a.x * b.y - a.y * b.x + a.z * b.w};
}

inline Quaternion normalized(Quaternion q) {
  const double n = std::sqrt(q.w * q.w + q.x * q.x + q.y * q.y + q.z * q.z);
  return {q.w / n, q.x / n, q.y / n, q.z / n};
}

// A uniformly random orientation: a unit quaternion with Gaussian components (Box-Muller), drawn
// in a fixed order so that a seed gives one orientation.
inline Quaternion random_orientation(Rng& rng) {
  auto gauss = [&] {
    const double u1 = std::max(rng.uniform(), 1e-300), u2 = rng.uniform();
    return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * kPi * u2);
  };
  const double a = gauss(), b = gauss(), c = gauss(), d = gauss();
  return normalized({a, b, c, d});
}

// v from the body frame to the world frame (q v q*), and back.
inline Vec3 to_world(Quaternion q, Vec3 v) {
  const Vec3 u{q.x, q.y, q.z};
  const Vec3 t = 2.0 * cross(u, v);
  return v + q.w * t + cross(u, t);
}
inline Vec3 to_body(Quaternion q, Vec3 v) { return to_world({q.w, -q.x, -q.y, -q.z}, v); }

struct RigidRotation {
  Quaternion orientation;   // body -> world
  Vec3 momentum_body;       // angular momentum in the body (principal) frame
  Vec3 inertia;             // principal moments, kg m2

  Vec3 angular_velocity_world() const {
    return to_world(orientation, {momentum_body.x / inertia.x, momentum_body.y / inertia.y, momentum_body.z / inertia.z});
  }
  Vec3 momentum_world() const { return to_world(orientation, momentum_body); }
  double kinetic_energy() const {
    const Vec3 p = momentum_body;
    return 0.5 * (p.x * p.x / inertia.x + p.y * p.y / inertia.y + p.z * p.z / inertia.z);
  }
};

namespace detail {
// Exact free rotation about body axis k for a time tau: the body turns by phi = tau L_k / I_k
// about its own axis k, so the body-frame momentum turns by -phi about that axis.
inline void rotate_about_body_axis(RigidRotation& b, int k, double tau) {
  const double phi = tau * b.momentum_body[k] / b.inertia[k];
  const double c = std::cos(phi), s = std::sin(phi);
  const int i = (k + 1) % 3, j = (k + 2) % 3;
  const double pi = b.momentum_body[i], pj = b.momentum_body[j];
  b.momentum_body[i] = c * pi + s * pj;
  b.momentum_body[j] = -s * pi + c * pj;
  Quaternion r{std::cos(0.5 * phi), 0, 0, 0};
  (k == 0 ? r.x : (k == 1 ? r.y : r.z)) = std::sin(0.5 * phi);
  b.orientation = b.orientation * r;
}
}  // namespace detail

// One step: kick by the world-frame torque over dt, then rotate freely for dt.
inline void advance_rotation(RigidRotation& b, Vec3 torque_world, double dt) {
  b.momentum_body += dt * to_body(b.orientation, torque_world);
  detail::rotate_about_body_axis(b, 2, 0.5 * dt);
  detail::rotate_about_body_axis(b, 1, 0.5 * dt);
  detail::rotate_about_body_axis(b, 0, dt);
  detail::rotate_about_body_axis(b, 1, 0.5 * dt);
  detail::rotate_about_body_axis(b, 2, 0.5 * dt);
  b.orientation = normalized(b.orientation);  // round-off only: each factor is a unit quaternion
}

}  // namespace demcal
