#pragma once
// Contact law 1: linear spring with Coulomb friction, the conventions of YADE's
// Ip2_FrictMat_FrictMat_FrictPhys + Law2_ScGeom_FrictPhys_CundallStrack:
//   kn = 2 E R1 R2 / (R1 + R2), ks = ratio * kn, Fn = kn * overlap (no tension),
//   Fs += -ks * (tangential relative velocity at the contact) * dt,  |Fs| <= Fn tan(phi).
// The relative velocity uses lever arms R1 n and R2 n (YADE's avoidGranularRatcheting form).
// Inline because it is the innermost loop of the engine.
#include "model.hpp"
#include "vec3.hpp"

namespace demcal {

inline double pair_normal_stiffness(const LinearLaw& law, double r1, double r2) {
  return 2.0 * law.young_pa * r1 * r2 / (r1 + r2);
}

// A wall counts as a sphere of the particle's own radius: kn = E R (what YADE applies).
inline double wall_normal_stiffness(const LinearLaw& law, double r) { return law.young_pa * r; }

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

struct PairResult {
  Vec3 force_on_i;   // force on i; j gets the opposite
  Vec3 torque_i;
  Vec3 torque_j;
  double normal_force_n;
};

// d = xj - xi, dist = |d| < ri + rj. shear is the pair's history, updated in place.
inline PairResult linear_pair_force(const LinearLaw& law, double tan_phi, double dt, double ri,
                                    double rj, Vec3 d, double dist, Vec3 vi, Vec3 vj, Vec3 wi,
                                    Vec3 wj, Vec3& shear) {
  const Vec3 n = (1.0 / dist) * d;  // from i to j
  const double overlap = ri + rj - dist;
  const double kn = pair_normal_stiffness(law, ri, rj);
  const double ks = law.stiffness_ratio * kn;
  const double fn = kn * overlap;

  rotate_shear_to_plane(shear, n, wi, wj, dt);
  // Relative velocity of j with respect to i at the contact point.
  Vec3 vrel = (vj + cross(wj, -rj * n)) - (vi + cross(wi, ri * n));
  Vec3 vt = vrel - dot(vrel, n) * n;
  shear -= (ks * dt) * vt;
  const double max_fs = fn * tan_phi;
  const double fs2 = norm2(shear);
  if (fs2 > max_fs * max_fs) shear = (max_fs / std::sqrt(fs2)) * shear;

  PairResult r;
  r.force_on_i = -fn * n - shear;
  // Lever arms from each centre to the contact point, (R - overlap/2) along the normal.
  r.torque_i = (ri - 0.5 * overlap) * cross(n, r.force_on_i);
  r.torque_j = (rj - 0.5 * overlap) * cross(n, r.force_on_i);
  r.normal_force_n = fn;
  return r;
}

}  // namespace demcal
