// Wall control, following YADE's TriaxialStressController (Chareyre) so that a spec gives the
// same sample in both engines:
// - stress servo: translation = (sigma_target A - F) / k_wall, k_wall the summed kn of the wall's
//   contacts (refreshed every stiffness_update_interval steps and in the first 100); capped at
//   v_max_axis dt with v_max_axis = 3 L_axis / (Lx + Ly + Lz) * max_wall_speed; then smoothed,
//   u <- (1 - stress_damping) translation + 0.8 u, and the wall moves u per step;
// - strain-rate walls approach 0.5 rate L each, v <- v + (0.5 rate L - v)(1 - strain_damping).
#include <algorithm>
#include <cmath>

#include "engine.hpp"

namespace demcal {

void control_walls(const Model& model, State& s) {
  Walls& w = s.walls;
  const ServoOptions& opt = model.servo;
  const double dt = model.dt_s;
  const double lx = w.length(0), ly = w.length(1), lz = w.length(2);
  const double sum = lx + ly + lz;
  const double lengths[3] = {lx, ly, lz};
  const bool refresh = (s.step % opt.stiffness_update_interval == 0) || s.step < 100;
  if (refresh) w.stiffness_used = w.contact_stiffness;

  for (int k = 0; k < 6; ++k) {
    const int axis = k / 2;
    switch (w.mode[k]) {
      case WallMode::fixed:
        w.inward_speed_m_s[k] = 0;
        break;
      case WallMode::stress_servo: {
        const double v_max = 3.0 * lengths[axis] / sum * opt.max_wall_speed_m_s;
        double translation = w.target_stress_pa[k] * w.area(k) - w.force_n[k];
        if (translation != 0) {
          if (w.stiffness_used[k] != 0) {
            translation /= w.stiffness_used[k];
            translation = std::copysign(std::min(std::abs(translation), v_max * dt), translation);
          } else {
            translation = std::copysign(v_max * dt, translation);
          }
        }
        w.previous_translation[k] = (1.0 - opt.stress_damping) * translation + 0.8 * w.previous_translation[k];
        w.inward_speed_m_s[k] = w.previous_translation[k] / dt;
        break;
      }
      case WallMode::velocity:
        w.inward_speed_m_s[k] = w.prescribed_speed_m_s[k];
        break;
      case WallMode::strain_rate: {
        const double target = 0.5 * w.axial_strain_rate_per_s * lengths[axis];
        w.inward_speed_m_s[k] += (target - w.inward_speed_m_s[k]) * (1.0 - opt.strain_damping);
        break;
      }
    }
  }
}

void move_walls(const Model& model, State& s) {
  Walls& w = s.walls;
  for (int k = 0; k < 6; ++k) {
    const double inward = (k % 2 == 0) ? 1.0 : -1.0;
    w.position_m[k] += inward * w.inward_speed_m_s[k] * model.dt_s;
  }
  for (WallBlock& b : w.blocks) {
    const Vec3 shift = model.dt_s * b.velocity_m_s;
    b.lo_m += shift;
    b.hi_m += shift;
  }
}

}  // namespace demcal
