#pragma once
// One free sphere's leapfrog step with Cundall damping (integrator.cpp has the scheme). Shared by
// the integration stage and the one-thread force stage, which advances each sphere as soon as its
// row completes its force (forces.cpp): the same arithmetic in the same order, so the same bits.
#include <cmath>

#include "model.hpp"
#include "state.hpp"

namespace demcal {

inline double damping_sign(double x) { return (x > 0) - (x < 0); }

// YADE's cundallDamp2nd: each component scaled by 1 - lambda sign(a (v + a dt/2)).
inline void damp(Vec3& acc, Vec3 vel, double lambda, double half_dt) {
  acc.x *= 1.0 - lambda * damping_sign(acc.x * (vel.x + half_dt * acc.x));
  acc.y *= 1.0 - lambda * damping_sign(acc.y * (vel.y + half_dt * acc.y));
  acc.z *= 1.0 - lambda * damping_sign(acc.z * (vel.z + half_dt * acc.z));
}

// The largest of two squared displacements, where NaN counts as infinity: (!(d2 <= max)) catches
// NaN, so a blow-up is never taken for a small move. step() skips the rebuild for a non-finite
// value and check_state reports the blow-up. A maximum does not depend on the order it is taken in,
// so threads may take it in any order.
inline void take_max(double& max_disp2, double d2) {
  if (!(d2 <= max_disp2)) max_disp2 = std::isnan(d2) ? INFINITY : d2;
}

struct SphereAdvance {
  double dt, half_dt, lambda;
  Vec3 g;
  bool gravity;
  Vec3* pos;
  Vec3* vel;
  Vec3* ang;
  const Vec3* force;
  const Vec3* torque;
  const Vec3* at_build;
  const double* inv_mass;
  const double* inv_inertia;

  SphereAdvance(const Model& model, State& s)
      : dt(model.dt_s), half_dt(0.5 * model.dt_s), lambda(model.damping), g(model.gravity_m_s2),
        gravity(g.x != 0.0 || g.y != 0.0 || g.z != 0.0), pos(s.position_m.data()), vel(s.velocity_m_s.data()),
        ang(s.angular_velocity.data()), force(s.force_n.data()), torque(s.torque_nm.data()),
        at_build(s.neighbors.position_at_build.data()), inv_mass(s.inv_mass.data()), inv_inertia(s.inv_inertia.data()) {}

  // Advances sphere i (not a clump member) and returns its squared move since the last list build.
  double operator()(size_t i) const {
    Vec3 a = inv_mass[i] * force[i];
    if (gravity && inv_mass[i] != 0.0) a += g;  // a body of zero inverse mass is held in place
    damp(a, vel[i], lambda, half_dt);
    vel[i] += dt * a;
    pos[i] += dt * vel[i];
    Vec3 alpha = inv_inertia[i] * torque[i];
    damp(alpha, ang[i], lambda, half_dt);
    ang[i] += dt * alpha;
    return norm2(pos[i] - at_build[i]);
  }
};

}  // namespace demcal
