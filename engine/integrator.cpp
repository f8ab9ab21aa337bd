// Leapfrog integration with Cundall non-viscous damping, in YADE NewtonIntegrator's form
// (cundallDamp2nd): each acceleration component is scaled by 1 - lambda sign(a_i (v_i + a_i dt/2)),
// i.e. damping opposes the motion at mid-step; then v += a dt, x += v dt. Same for rotation.
// Spheres need no orientation: their contact geometry does not depend on it.
#include <cmath>

#include "engine.hpp"

namespace demcal {

namespace {
inline double sign(double x) { return (x > 0) - (x < 0); }

inline void damp(Vec3& acc, Vec3 vel, double lambda, double half_dt) {
  acc.x *= 1.0 - lambda * sign(acc.x * (vel.x + half_dt * acc.x));
  acc.y *= 1.0 - lambda * sign(acc.y * (vel.y + half_dt * acc.y));
  acc.z *= 1.0 - lambda * sign(acc.z * (vel.z + half_dt * acc.z));
}
}  // namespace

double integrate_particles(const Model& model, State& s) {
  const size_t n = s.size();
  const double dt = model.dt_s, half_dt = 0.5 * dt, lambda = model.damping;
  Vec3* pos = s.position_m.data();
  Vec3* vel = s.velocity_m_s.data();
  Vec3* ang = s.angular_velocity.data();
  const Vec3* force = s.force_n.data();
  const Vec3* torque = s.torque_nm.data();
  const Vec3* at_build = s.neighbors.position_at_build.data();
  double max_disp2 = 0;
  for (size_t i = 0; i < n; ++i) {
    Vec3 a = s.inv_mass[i] * force[i];
    damp(a, vel[i], lambda, half_dt);
    vel[i] += dt * a;
    pos[i] += dt * vel[i];
    Vec3 alpha = s.inv_inertia[i] * torque[i];
    damp(alpha, ang[i], lambda, half_dt);
    ang[i] += dt * alpha;
    const double d2 = norm2(pos[i] - at_build[i]);
    // NaN fails every comparison; (!(d2 <= max)) catches it and turns it into infinity, so a
    // blow-up is never taken for a small move. step() skips the rebuild for a non-finite value and
    // check_state reports the blow-up.
    if (!(d2 <= max_disp2)) max_disp2 = std::isnan(d2) ? INFINITY : d2;
  }
  return max_disp2;
}

}  // namespace demcal
