#pragma once
// Rolling resistance, a sub-model that any contact law carries (ContactLaw::rolling_convention): the
// bending part of YADE's incremental moment laws (Law2_ScGeom6D_CohFrictPhys_CohesionMoment,
// Law2_ScGeom_MindlinPhys_Mindlin with includeMoment), an elastic-plastic spring ("type C", Ai et
// al. 2011) on the pair's relative rotation:
//   M -= kr * (w_i - w_j)_bending * dt,  |M| <= eta * |Fn| * lever,
// M acting on i and -M on j, so it adds no force and conserves angular momentum. Twisting (the spin
// about the normal) is left free (YADE's ktwist = 0, alphaKtw = 0). The stiffness and lever follow
// the convention (contact_law.hpp): relative, kr = alpha ks R1 R2 with the law's own ks at this
// contact (each law's relative_rolling_stiffness) and lever min(R1, R2); yade_mindlin, kr a constant
// and lever (R1 + R2)/2, walls included (a wall's lever is the sphere's radius, as YADE measures).
#include <algorithm>
#include <cmath>

#include "contact_kinematics.hpp"
#include "contact_law.hpp"

namespace demcal {

// The lever of the limit eta |Fn| lever for a pair of radii ri, rj.
inline double rolling_limit_lever_m(const ContactLaw& law, double ri, double rj) {
  return law.rolling_convention == RollingConvention::yade_mindlin ? 0.5 * (ri + rj) : std::min(ri, rj);
}

// Updates the pair's rolling moment (on i) in place. kr the spring's stiffness (N m/rad), max_moment_nm
// the limit eta |Fn| lever, n the unit normal from i to j.
inline void update_rolling_moment(double kr, double max_moment_nm, double dt, Vec3 n, Vec3 wi, Vec3 wj, Vec3& moment) {
  rotate_shear_to_plane(moment, n, wi, wj, dt);  // kept on the contact plane as the shear spring is
  const Vec3 wrel = wi - wj;
  const Vec3 bending = wrel - dot(wrel, n) * n;
  moment -= (kr * dt) * bending;
  const double m2 = norm2(moment);
  if (m2 > max_moment_nm * max_moment_nm) moment = m2 > 0 ? (max_moment_nm / std::sqrt(m2)) * moment : Vec3{};
}

}  // namespace demcal
