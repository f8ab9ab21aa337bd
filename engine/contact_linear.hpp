#pragma once
// Contact law "linear": linear spring with Coulomb friction, the conventions of YADE's
// Ip2_FrictMat_FrictMat_FrictPhys + Law2_ScGeom_FrictPhys_CundallStrack:
//   kn = 2 E R1 R2 / (R1 + R2), ks = ratio * kn, Fn = kn * overlap (no tension),
//   Fs += -ks * (tangential relative velocity at the contact) * dt,  |Fs| <= Fn tan(phi).
// Against a wall: kn = E R. Spheres of two materials mix as below.
#include "contact_kinematics.hpp"
#include "contact_law.hpp"
#include "model.hpp"

namespace demcal {

inline double pair_normal_stiffness(const ContactLaw& law, double r1, double r2) {
  return 2.0 * law.young_pa * r1 * r2 / (r1 + r2);
}

// A wall counts as a sphere of the particle's own radius: kn = E R (what YADE applies).
inline double wall_normal_stiffness(const ContactLaw& law, double r) { return law.young_pa * r; }

// Two materials meet as YADE's Ip2_FrictMat_FrictMat_FrictPhys mixes them:
//   kn = 2 E1R1 E2R2 / (E1R1 + E2R2),  ks = 2 E1R1v1 E2R2v2 / (E1R1v1 + E2R2v2),  v = stiffness_ratio.
// For one material these are kn and ks above (up to rounding); pairs of one material keep those.
inline double mixed_normal_stiffness(const ContactLaw& li, const ContactLaw& lj, double ri, double rj) {
  const double a = li.young_pa * ri, b = lj.young_pa * rj;
  return 2.0 * a * b / (a + b);
}
inline double mixed_shear_stiffness(const ContactLaw& li, const ContactLaw& lj, double ri, double rj) {
  const double a = li.young_pa * ri * li.stiffness_ratio, b = lj.young_pa * rj * lj.stiffness_ratio;
  return 2.0 * a * b / (a + b);
}

// d = xj - xi, dist = |d| < ri + rj, kn and ks the pair's stiffnesses. shear is the pair's history,
// updated in place.
inline PairResult linear_pair_force_with(double kn, double ks, double tan_phi, double dt, double ri, double rj, Vec3 d,
                                         double dist, Vec3 vi, Vec3 vj, Vec3 wi, Vec3 wj, Vec3& shear) {
  const Vec3 n = (1.0 / dist) * d;  // from i to j
  const double overlap = ri + rj - dist;
  const double fn = kn * overlap;
  update_shear_force(shear, ks, fn, tan_phi, dt, n, ri, rj, vi, vj, wi, wj);
  return pair_result(n, fn, shear, overlap, ri, rj);
}

// Two spheres of one material.
inline PairResult linear_pair_force(const ContactLaw& law, double tan_phi, double dt, double ri, double rj, Vec3 d,
                                    double dist, Vec3 vi, Vec3 vj, Vec3 wi, Vec3 wj, Vec3& shear) {
  const double kn = pair_normal_stiffness(law, ri, rj);
  return linear_pair_force_with(kn, law.stiffness_ratio * kn, tan_phi, dt, ri, rj, d, dist, vi, vj, wi, wj, shear);
}

// overlap = r - (distance from the centre to the wall) > 0.
inline WallContact linear_wall_force(const ContactLaw& law, double r, double overlap) {
  const double k = wall_normal_stiffness(law, r);
  return {k * overlap, k};
}

// The law as the force stage uses it (forces.cpp): pair() and wall() for spheres of the Model's
// material (class 0), pair_between() and wall_of() for classes given (Model::extra_materials).
struct LinearContact {
  explicit LinearContact(const Model& model) : law(model.law) {
    laws[0] = &model.law;
    for (size_t c = 0; c < model.extra_materials.size(); ++c) laws[c + 1] = &model.extra_materials[c].law;
  }
  PairResult pair(double tan_phi, double dt, double ri, double rj, Vec3 d, double dist, Vec3 vi, Vec3 vj, Vec3 wi,
                  Vec3 wj, Vec3& shear) const {
    return linear_pair_force(law, tan_phi, dt, ri, rj, d, dist, vi, vj, wi, wj, shear);
  }
  PairResult pair_between(int ci, int cj, double tan_phi, double dt, double ri, double rj, Vec3 d, double dist, Vec3 vi,
                          Vec3 vj, Vec3 wi, Vec3 wj, Vec3& shear) const {
    if (ci == cj) return linear_pair_force(*laws[ci], tan_phi, dt, ri, rj, d, dist, vi, vj, wi, wj, shear);
    const ContactLaw &li = *laws[ci], &lj = *laws[cj];
    return linear_pair_force_with(mixed_normal_stiffness(li, lj, ri, rj), mixed_shear_stiffness(li, lj, ri, rj), tan_phi, dt,
                                  ri, rj, d, dist, vi, vj, wi, wj, shear);
  }
  // The relative rolling spring kr = alpha ks R1 R2 of two class-0 spheres, with ks = ratio kn
  // (contact_rolling.hpp), multiplied as (alpha ratio) kn R1 R2: the order stored runs were made in.
  double relative_rolling_stiffness(double ri, double rj, double) const {
    return law.rolling_stiffness * law.stiffness_ratio * pair_normal_stiffness(law, ri, rj) * ri * rj;
  }
  WallContact wall(double r, double overlap) const { return linear_wall_force(law, r, overlap); }
  WallContact wall_of(int c, double r, double overlap) const { return linear_wall_force(*laws[c], r, overlap); }
  const ContactLaw& law;
  const ContactLaw* laws[kMaxMaterials] = {};
};

}  // namespace demcal
