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
// Spheres of two materials mix as below.
#include <cmath>

#include "contact_kinematics.hpp"
#include "contact_law.hpp"
#include "model.hpp"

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

// Two materials meet as Mindlin's theory mixes them (Johnson, Contact Mechanics, 3.1 and 7.2), which is
// what YADE 2023.02 (Debian 12) computes in Ip2_FrictMat_FrictMat_MindlinPhys (measured:
// experiments/jimenez/reference/yade_two_materials.csv; older YADE averaged G and nu instead):
//   1/E* = (1 - nu1^2)/E1 + (1 - nu2^2)/E2,  1/G* = (2 - nu1)/G1 + (2 - nu2)/G2.
// For one material these are the moduli above (up to rounding); pairs of one material keep those.
inline HertzMindlinModuli hertz_mindlin_mixed_moduli(const ContactLaw& a, const ContactLaw& b) {
  const double na = a.poisson_ratio, nb = b.poisson_ratio;
  const double ga = a.young_pa / (2.0 * (1.0 + na)), gb = b.young_pa / (2.0 * (1.0 + nb));
  return {1.0 / ((1.0 - na * na) / a.young_pa + (1.0 - nb * nb) / b.young_pa), 1.0 / ((2.0 - na) / ga + (2.0 - nb) / gb)};
}

// The radius of the contact area, a = sqrt(R* d), R* = R1 R2 / (R1 + R2), d the overlap.
inline double hertz_contact_radius_m(double ri, double rj, double overlap) { return std::sqrt(ri * rj / (ri + rj) * overlap); }

inline PairResult hertz_mindlin_pair_force(const HertzMindlinModuli& m, double tan_phi, double dt, double ri, double rj,
                                           Vec3 d, double dist, Vec3 vi, Vec3 vj, Vec3 wi, Vec3 wj, Vec3& shear) {
  const Vec3 n = (1.0 / dist) * d;  // from i to j
  const double overlap = ri + rj - dist;
  const double contact_radius_m = hertz_contact_radius_m(ri, rj, overlap);
  const double fn = (4.0 / 3.0) * m.effective_young_pa * contact_radius_m * overlap;
  const double ks = 8.0 * m.effective_shear_pa * contact_radius_m;
  update_shear_force(shear, ks, fn, tan_phi, dt, n, ri, rj, vi, vj, wi, wj);
  return pair_result(n, fn, shear, overlap, ri, rj);
}

inline WallContact hertz_mindlin_wall_force(const HertzMindlinModuli& m, double r, double overlap) {
  const double contact_radius_m = std::sqrt(0.5 * r * overlap);
  return {(4.0 / 3.0) * m.effective_young_pa * contact_radius_m * overlap, 2.0 * m.effective_young_pa * contact_radius_m};
}

// The law as the force stage uses it (forces.cpp): pair() and wall() for spheres of the Model's
// material (class 0), pair_between() and wall_of() for classes given (Model::extra_materials), with
// each class pair's moduli computed once.
struct HertzMindlinContact {
  explicit HertzMindlinContact(const Model& model) : moduli(hertz_mindlin_moduli(model.law)), alpha(model.law.rolling_stiffness) {
    const ContactLaw* laws[kMaxMaterials] = {&model.law};
    const int classes = 1 + static_cast<int>(model.extra_materials.size());
    for (int c = 1; c < classes; ++c) laws[c] = &model.extra_materials[c - 1].law;
    for (int a = 0; a < classes; ++a)
      for (int b = 0; b < classes; ++b)
        between[a][b] = a == b ? hertz_mindlin_moduli(*laws[a]) : hertz_mindlin_mixed_moduli(*laws[a], *laws[b]);
  }
  PairResult pair(double tan_phi, double dt, double ri, double rj, Vec3 d, double dist, Vec3 vi, Vec3 vj, Vec3 wi,
                  Vec3 wj, Vec3& shear) const {
    return hertz_mindlin_pair_force(moduli, tan_phi, dt, ri, rj, d, dist, vi, vj, wi, wj, shear);
  }
  PairResult pair_between(int ci, int cj, double tan_phi, double dt, double ri, double rj, Vec3 d, double dist, Vec3 vi,
                          Vec3 vj, Vec3 wi, Vec3 wj, Vec3& shear) const {
    return hertz_mindlin_pair_force(between[ci][cj], tan_phi, dt, ri, rj, d, dist, vi, vj, wi, wj, shear);
  }
  // The relative rolling spring kr = alpha ks R1 R2 (contact_rolling.hpp) of two class-0 spheres at
  // centre distance dist, with the pair's no-slip ks = 8 G* sqrt(R* d): the spring stiffens with the
  // contact, as ks does. (Worked out again here rather than carried out of pair(), which would cost
  // every contact of every law a stored value.)
  double relative_rolling_stiffness(double ri, double rj, double dist) const {
    return alpha * (8.0 * moduli.effective_shear_pa * hertz_contact_radius_m(ri, rj, ri + rj - dist)) * ri * rj;
  }
  WallContact wall(double r, double overlap) const { return hertz_mindlin_wall_force(moduli, r, overlap); }
  WallContact wall_of(int c, double r, double overlap) const { return hertz_mindlin_wall_force(between[c][c], r, overlap); }
  HertzMindlinModuli moduli;
  double alpha;  // the relative convention's rolling_stiffness
  HertzMindlinModuli between[kMaxMaterials][kMaxMaterials] = {};
};

}  // namespace demcal
