#pragma once
// Contact law option: rolling resistance between particles, the bending part of YADE's
// Law2_ScGeom6D_CohFrictPhys_CohesionMoment (incremental form) with the stiffness and limit of
// Ip2_CohFrictMat_CohFrictMat_CohFrictPhys for two grains of one material:
//   kr = alpha_r * ks * R1 R2,  M -= kr * (w_i - w_j)_bending * dt,  |M| <= eta_r * Fn * min(R1, R2).
// M acts on i and -M on j, so it adds no force and conserves angular momentum. Twisting (the
// spin about the normal) is left free, as in YADE without twist stiffness. Walls get none.
#include <algorithm>
#include <cmath>

#include "contact_linear.hpp"

namespace demcal {

inline double pair_rolling_stiffness(const ContactLaw& law, double ri, double rj) {
  return law.rolling_stiffness * law.stiffness_ratio * pair_normal_stiffness(law, ri, rj) * ri * rj;
}

// Updates the pair's rolling moment (on i) in place. n is the unit normal from i to j, fn >= 0
// the normal force, eta the rolling limit in use (the protocol switches it like friction).
inline void update_rolling_moment(const ContactLaw& law, double eta, double dt, double ri, double rj, Vec3 n,
                                  double fn, Vec3 wi, Vec3 wj, Vec3& moment) {
  rotate_shear_to_plane(moment, n, wi, wj, dt);  // kept on the contact plane as the shear spring is
  const Vec3 wrel = wi - wj;
  const Vec3 bending = wrel - dot(wrel, n) * n;
  moment -= (pair_rolling_stiffness(law, ri, rj) * dt) * bending;
  const double max_m = eta * fn * std::min(ri, rj);
  const double m2 = norm2(moment);
  if (m2 > max_m * max_m) moment = m2 > 0 ? (max_m / std::sqrt(m2)) * moment : Vec3{};
}

}  // namespace demcal
