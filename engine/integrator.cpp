// Leapfrog integration with Cundall non-viscous damping, in YADE NewtonIntegrator's form
// (cundallDamp2nd): each acceleration component is scaled by 1 - lambda sign(a_i (v_i + a_i dt/2)),
// i.e. damping opposes the motion at mid-step; then v += a dt, x += v dt. Same for rotation.
// Spheres need no orientation: their contact geometry does not depend on it. Clumps sum their
// members' forces and torques, are damped the same way on their centroid velocity and (to first
// order, on the torque) on their angular velocity, move by a leapfrog and rigid_rotation.hpp, and
// place their members from the new pose.
#include <cmath>

#include "engine.hpp"
#include "sphere_advance.hpp"

namespace demcal {

double integrate_particles(const Model& model, State& s) {
  const long n = static_cast<long>(s.size());
  const SphereAdvance advance(model, s);
  const bool clumped = !s.clump_of.empty();
  double max_disp2 = 0;
  const int threads = model.threads;
#pragma omp parallel num_threads(threads) if (threads > 1)
  {
    double thread_max = 0;
#pragma omp for schedule(static) nowait
    for (long i = 0; i < n; ++i)
      if (!clumped || s.clump_of[i] < 0) take_max(thread_max, advance(static_cast<size_t>(i)));
#pragma omp critical(demcal_integrate_max)
    take_max(max_disp2, thread_max);
  }
  take_max(max_disp2, integrate_clumps(model, s));
  return max_disp2;
}

double integrate_clumps(const Model& model, State& s) {
  const double dt = model.dt_s, half_dt = 0.5 * dt, lambda = model.damping;
  Vec3* pos = s.position_m.data();
  Vec3* vel = s.velocity_m_s.data();
  Vec3* ang = s.angular_velocity.data();
  const Vec3* force = s.force_n.data();
  const Vec3* torque = s.torque_nm.data();
  const Vec3* at_build = s.neighbors.position_at_build.data();
  const Vec3 g = model.gravity_m_s2;
  const bool gravity = g.x != 0.0 || g.y != 0.0 || g.z != 0.0;
  const int threads = model.threads;
  double max_disp2 = 0;
  Clumps& c = s.clumps;
  const long clumps = static_cast<long>(c.size());
#pragma omp parallel num_threads(threads) if (threads > 1 && clumps > 1)
  {
    double thread_max = 0;
#pragma omp for schedule(static) nowait
    for (long k = 0; k < clumps; ++k) {
      Vec3 f{}, t{};
      for (uint32_t m = c.member_start[k]; m < c.member_start[k + 1]; ++m) {
        const uint32_t i = c.member[m];
        f += force[i];
        t += torque[i] + cross(pos[i] - c.position_m[k], force[i]);
      }
      Vec3 a = c.inv_mass[k] * f;
      if (gravity && c.inv_mass[k] != 0.0) a += g;
      damp(a, c.velocity_m_s[k], lambda, half_dt);
      c.velocity_m_s[k] += dt * a;
      c.position_m[k] += dt * c.velocity_m_s[k];
      const Vec3 w = c.rotation[k].angular_velocity_world();
      t.x *= 1.0 - lambda * damping_sign(t.x * w.x);
      t.y *= 1.0 - lambda * damping_sign(t.y * w.y);
      t.z *= 1.0 - lambda * damping_sign(t.z * w.z);
      advance_rotation(c.rotation[k], t, dt);
      const Vec3 w_new = c.rotation[k].angular_velocity_world();
      for (uint32_t m = c.member_start[k]; m < c.member_start[k + 1]; ++m) {
        const uint32_t i = c.member[m];
        const Vec3 arm = to_world(c.rotation[k].orientation, c.member_offset_body[m]);
        pos[i] = c.position_m[k] + arm;
        vel[i] = c.velocity_m_s[k] + cross(w_new, arm);
        ang[i] = w_new;
        take_max(thread_max, norm2(pos[i] - at_build[i]));
      }
    }
#pragma omp critical(demcal_integrate_max)
    take_max(max_disp2, thread_max);
  }
  return max_disp2;
}

}  // namespace demcal
