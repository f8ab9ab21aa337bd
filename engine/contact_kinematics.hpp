#pragma once
// What every contact law shares: the tangential spring kept on the contact plane, the incremental
// Coulomb-capped shear update, and the pair's forces and torques from its normal and shear force.
// Inline because it is the innermost loop of the engine.
#include <cmath>

#include "vec3.hpp"

namespace demcal {

// Keeps the stored shear force on the current contact plane: project it onto the new plane (as
// LAMMPS gran/hooke/history does), then turn it with the pair's spin about the normal (YADE's
// twist term). YADE instead rotates by n_old x n_new, which needs the old normal per pair; both are
// first order in the rotation per step and differ in magnitude only at second order (~1e-10 per
// step here), so we keep the cheaper projection and store no normal.
inline void rotate_shear_to_plane(Vec3& shear, Vec3 n, Vec3 wi, Vec3 wj, double dt) {
  shear -= dot(shear, n) * n;
  Vec3 twist = (0.5 * dt * dot(n, wi + wj)) * n;
  shear -= cross(shear, twist);
}

// Fs += -ks (tangential relative velocity at the contact) dt, |Fs| <= Fn tan(phi), with lever arms
// R1 n and R2 n (YADE's avoidGranularRatcheting form). n is the unit normal from i to j.
inline void update_shear_force(Vec3& shear, double ks, double fn, double tan_phi, double dt, Vec3 n, double ri,
                               double rj, Vec3 vi, Vec3 vj, Vec3 wi, Vec3 wj) {
  rotate_shear_to_plane(shear, n, wi, wj, dt);
  // Relative velocity of j with respect to i at the contact point.
  Vec3 vrel = (vj + cross(wj, -rj * n)) - (vi + cross(wi, ri * n));
  Vec3 vt = vrel - dot(vrel, n) * n;
  shear -= (ks * dt) * vt;
  const double max_fs = fn * tan_phi;
  const double fs2 = norm2(shear);
  if (fs2 > max_fs * max_fs) shear = (max_fs / std::sqrt(fs2)) * shear;
}

struct PairResult {
  Vec3 force_on_i;   // force on i; j gets the opposite
  Vec3 torque_i;
  Vec3 torque_j;
  double normal_force_n;
};

inline PairResult pair_result(Vec3 n, double fn, Vec3 shear, double overlap, double ri, double rj) {
  PairResult r;
  r.force_on_i = -fn * n - shear;
  // Lever arms from each centre to the contact point, (R - overlap/2) along the normal.
  r.torque_i = (ri - 0.5 * overlap) * cross(n, r.force_on_i);
  r.torque_j = (rj - 0.5 * overlap) * cross(n, r.force_on_i);
  r.normal_force_n = fn;
  return r;
}

// A particle against a wall (frictionless plane): the normal force and the contact's tangent
// stiffness dF/d(overlap), which the stress servo sums (YADE's TriaxialStressController sums kn).
struct WallContact {
  double force_n;
  double stiffness_n_m;
};

}  // namespace demcal
