#pragma once
// Contact law "hertz_mindlin": Hertz normal force with the no-slip Mindlin tangential stiffness and
// a Coulomb cap, the conventions of YADE's Ip2_FrictMat_FrictMat_MindlinPhys +
// Law2_ScGeom_MindlinPhys_Mindlin (no viscous damping, no adhesion) for grains of one material:
//   E* = E / (2 (1 - nu^2)),  G* = G / (2 (2 - nu)),  G = E / (2 (1 + nu)),  R* = R1 R2 / (R1 + R2),
//   Fn = (4/3) E* sqrt(R*) d^(3/2),  ks = 8 G* sqrt(R* d),
//   Fs += -ks(d) * (tangential relative velocity at the contact) * dt,  |Fs| <= Fn tan(phi),
// d the overlap. The tangential spring is incremental with the stiffness at the current overlap, as
// YADE's law (no Mindlin-Deresiewicz unloading correction). A wall is a virtual sphere of the
// particle's own radius and material (YADE's Ig2_Box_Sphere_ScGeom): R* = R/2, same E*, and no
// friction; its tangent stiffness dFn/dd = 2 E* sqrt(R* d) feeds the servo (YADE's kn = 3/2 kno sqrt(d)).
#include <cmath>

#include "contact_kinematics.hpp"
#include "contact_law.hpp"

namespace demcal {

struct HertzMindlinModuli {
  double effective_young_pa;  // E*
  double effective_shear_pa;  // G*
};

inline HertzMindlinModuli hertz_mindlin_moduli(const ContactLaw& law) {
  const double nu = law.poisson_ratio;
  const double shear_modulus_pa = law.young_pa / (2.0 * (1.0 + nu));
  return {law.young_pa / (2.0 * (1.0 - nu * nu)), shear_modulus_pa / (2.0 * (2.0 - nu))};
}

inline PairResult hertz_mindlin_pair_force(const HertzMindlinModuli& m, double tan_phi, double dt, double ri, double rj,
                                           Vec3 d, double dist, Vec3 vi, Vec3 vj, Vec3 wi, Vec3 wj, Vec3& shear) {
  const Vec3 n = (1.0 / dist) * d;  // from i to j
  const double overlap = ri + rj - dist;
  const double contact_radius_m = std::sqrt(ri * rj / (ri + rj) * overlap);  // a = sqrt(R* d)
  const double fn = (4.0 / 3.0) * m.effective_young_pa * contact_radius_m * overlap;
  const double ks = 8.0 * m.effective_shear_pa * contact_radius_m;
  update_shear_force(shear, ks, fn, tan_phi, dt, n, ri, rj, vi, vj, wi, wj);
  return pair_result(n, fn, shear, overlap, ri, rj);
}

inline WallContact hertz_mindlin_wall_force(const HertzMindlinModuli& m, double r, double overlap) {
  const double contact_radius_m = std::sqrt(0.5 * r * overlap);
  return {(4.0 / 3.0) * m.effective_young_pa * contact_radius_m * overlap, 2.0 * m.effective_young_pa * contact_radius_m};
}

// The law as the force stage uses it (forces.cpp).
struct HertzMindlinContact {
  explicit HertzMindlinContact(const ContactLaw& law) : moduli(hertz_mindlin_moduli(law)) {}
  PairResult pair(double tan_phi, double dt, double ri, double rj, Vec3 d, double dist, Vec3 vi, Vec3 vj, Vec3 wi,
                  Vec3 wj, Vec3& shear) const {
    return hertz_mindlin_pair_force(moduli, tan_phi, dt, ri, rj, d, dist, vi, vj, wi, wj, shear);
  }
  WallContact wall(double r, double overlap) const { return hertz_mindlin_wall_force(moduli, r, overlap); }
  HertzMindlinModuli moduli;
};

}  // namespace demcal
