#pragma once
// Contact law "linear": linear spring with Coulomb friction, the conventions of YADE's
// Ip2_FrictMat_FrictMat_FrictPhys + Law2_ScGeom_FrictPhys_CundallStrack:
//   kn = 2 E R1 R2 / (R1 + R2), ks = ratio * kn, Fn = kn * overlap (no tension),
//   Fs += -ks * (tangential relative velocity at the contact) * dt,  |Fs| <= Fn tan(phi).
// Against a wall: kn = E R.
#include "contact_kinematics.hpp"
#include "contact_law.hpp"

namespace demcal {

inline double pair_normal_stiffness(const ContactLaw& law, double r1, double r2) {
  return 2.0 * law.young_pa * r1 * r2 / (r1 + r2);
}

// A wall counts as a sphere of the particle's own radius: kn = E R (what YADE applies).
inline double wall_normal_stiffness(const ContactLaw& law, double r) { return law.young_pa * r; }

// d = xj - xi, dist = |d| < ri + rj. shear is the pair's history, updated in place.
inline PairResult linear_pair_force(const ContactLaw& law, double tan_phi, double dt, double ri, double rj, Vec3 d,
                                    double dist, Vec3 vi, Vec3 vj, Vec3 wi, Vec3 wj, Vec3& shear) {
  const Vec3 n = (1.0 / dist) * d;  // from i to j
  const double overlap = ri + rj - dist;
  const double kn = pair_normal_stiffness(law, ri, rj);
  const double ks = law.stiffness_ratio * kn;
  const double fn = kn * overlap;
  update_shear_force(shear, ks, fn, tan_phi, dt, n, ri, rj, vi, vj, wi, wj);
  return pair_result(n, fn, shear, overlap, ri, rj);
}

// overlap = r - (distance from the centre to the wall) > 0.
inline WallContact linear_wall_force(const ContactLaw& law, double r, double overlap) {
  const double k = wall_normal_stiffness(law, r);
  return {k * overlap, k};
}

// The law as the force stage uses it (forces.cpp).
struct LinearContact {
  explicit LinearContact(const ContactLaw& l) : law(l) {}
  PairResult pair(double tan_phi, double dt, double ri, double rj, Vec3 d, double dist, Vec3 vi, Vec3 vj, Vec3 wi,
                  Vec3 wj, Vec3& shear) const {
    return linear_pair_force(law, tan_phi, dt, ri, rj, d, dist, vi, vj, wi, wj, shear);
  }
  WallContact wall(double r, double overlap) const { return linear_wall_force(law, r, overlap); }
  const ContactLaw& law;
};

}  // namespace demcal
