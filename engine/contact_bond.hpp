#pragma once
// Contact law option for breakable asperities: the parallel bond of Potyondy & Cundall
// (2004), a cemented disc of radius Rb = radius_factor * min(R1, R2) between two spheres that
// carries force and moment in parallel with the contact, elastic until it breaks:
//   area A = pi Rb^2, I = pi Rb^4 / 4, J = pi Rb^4 / 2,
//   Fn = kn A Un (along n, tension positive), dFs = -ks A dUs, dMn = -ks J dThetaN, dMs = -kn I dThetaS,
//   sigma_max = Fn / A + |Ms| Rb / I (tension),  tau_max = |Fs| / A + |Mn| Rb / J,
//   broken when sigma_max >= normal_strength or tau_max >= shear_strength; then it carries nothing.
// The shear and moment increments come from the relative motion over one step, as for the linear
// law's shear spring. The normal force is total, from the opening Un (the centre distance less the
// one at installation): an increment from the relative velocity drifts on a spinning pair, since
// leapfrog velocities lag the positions by half a step (measured: an asperity on a clump spinning at
// 20 rad/s sank into its host by 2.6e-13 m per step).
// bonds.cpp applies it to the bonds of a State (asperities on clumps).
#include <cmath>

#include "contact_linear.hpp"
#include "model.hpp"
#include "state.hpp"
#include "vec3.hpp"

namespace demcal {

struct BondGeometry {
  double radius_m, area_m2, inertia_m4, polar_m4;
};
inline BondGeometry bond_geometry(const BondLaw& law, double ri, double rj) {
  const double rb = law.radius_factor * std::min(ri, rj), pi = kPi;
  return {rb, pi * rb * rb, 0.25 * pi * rb * rb * rb * rb, 0.5 * pi * rb * rb * rb * rb};
}

// Largest tensile and shear stresses on the bond's rim.
inline double bond_tensile_stress(const BondGeometry& g, const BondState& b) {
  return b.normal_force_n / g.area_m2 + norm(b.bending_moment_nm) * g.radius_m / g.inertia_m4;
}
inline double bond_shear_stress(const BondGeometry& g, const BondState& b) {
  return norm(b.shear_force_n) / g.area_m2 + std::abs(b.twist_moment_nm) * g.radius_m / g.polar_m4;
}

// One step. n: unit normal from i to j; opening_m: Un; vrel: velocity of j relative to i at the
// contact point (its normal part is not used); wi, wj: angular velocities. Returns true when the
// bond broke in this step.
inline bool update_bond(const BondLaw& law, double ri, double rj, Vec3 n, double opening_m, Vec3 vrel, Vec3 wi, Vec3 wj,
                        double dt, BondState& b) {
  if (b.broken) return false;
  const BondGeometry g = bond_geometry(law, ri, rj);
  // Keep the stored vectors on the current contact plane, as the shear spring of the linear law.
  rotate_shear_to_plane(b.shear_force_n, n, wi, wj, dt);
  rotate_shear_to_plane(b.bending_moment_nm, n, wi, wj, dt);
  const Vec3 dus = dt * (vrel - dot(vrel, n) * n);
  const Vec3 wrel = wi - wj;
  const double dtheta_n = dot(wrel, n) * dt;
  const Vec3 dtheta_s = dt * (wrel - dot(wrel, n) * n);
  b.normal_force_n = law.normal_stiffness_pa_m * g.area_m2 * opening_m;
  b.shear_force_n += (law.shear_stiffness_pa_m * g.area_m2) * dus;   // on i: pulled along j's motion
  b.twist_moment_nm -= law.shear_stiffness_pa_m * g.polar_m4 * dtheta_n;
  b.bending_moment_nm -= (law.normal_stiffness_pa_m * g.inertia_m4) * dtheta_s;
  if (bond_tensile_stress(g, b) >= law.normal_strength_pa || bond_shear_stress(g, b) >= law.shear_strength_pa) {
    b = BondState{};
    b.broken = true;
    return true;
  }
  return false;
}

}  // namespace demcal
