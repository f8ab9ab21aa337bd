// Bond stage: the parallel bonds of a State's asperities (contact_bond.hpp), added to the forces
// of the contact stage. The host is a clump member, so its share goes to the clump through the
// integrator like any member force; the asperity is a free sphere.
#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "contact_bond.hpp"
#include "engine.hpp"

namespace demcal {

void add_bond_forces(const Model& model, State& s) {
  Bonds& b = s.bonds;
  const double dt = model.dt_s;
  for (size_t k = 0; k < b.size(); ++k) {
    BondState& st = b.state[k];
    if (st.broken) continue;
    const uint32_t i = b.host[k], j = b.asperity[k];
    const double ri = s.radius_m[i], rj = s.radius_m[j];
    const Vec3 d = s.position_m[j] - s.position_m[i];
    const double dist = norm(d);
    const Vec3 n = (1.0 / dist) * d;
    // The bond disc sits in the middle of the gap (at the touching point when the pair touches).
    const Vec3 c = s.position_m[i] + (ri + 0.5 * (dist - ri - rj)) * n;
    const Vec3 arm_i = c - s.position_m[i], arm_j = c - s.position_m[j];
    const Vec3 vrel = (s.velocity_m_s[j] + cross(s.angular_velocity[j], arm_j)) -
                      (s.velocity_m_s[i] + cross(s.angular_velocity[i], arm_i));
    const double opening = dist - b.rest_distance_m[k];
    if (update_bond(model.bond, ri, rj, n, opening, vrel, s.angular_velocity[i], s.angular_velocity[j], dt, st)) {
      ++b.broken;
      continue;
    }
    const Vec3 f = st.normal_force_n * n + st.shear_force_n;  // on i
    const Vec3 m = st.twist_moment_nm * n + st.bending_moment_nm;
    s.force_n[i] += f;
    s.force_n[j] -= f;
    s.torque_nm[i] += cross(arm_i, f) + m;
    s.torque_nm[j] -= cross(arm_j, f) + m;
  }
}

// A free sphere's P-wave step R sqrt(rho / E) belongs to its contact stiffness E R. A bonded
// asperity is held by its contact and its bond in parallel, so its step is that of a sphere whose
// stiffness is their sum: R sqrt(rho / E) sqrt(E R / (kc + kb)). kb takes the larger bond stiffness
// per area times the area, and the bond's rotational stiffness relative to the asperity's inertia
// where that is the stiffer mode (bending kn I and twisting ks J against 2/5 m r^2: a factor
// Rb^2 / (0.8 r^2) over the translational one).
double bond_time_step(const Model& model, const State& s) {
  // Bonds are offered with the linear law only (ContactLawInfo::asperity_bonds); the spec refuses others.
  if (s.bonds.size() && model.law.kind != ContactLawKind::linear)
    throw std::logic_error("asperity bonds need the linear contact law");
  double dt = INFINITY;
  const BondLaw& law = model.bond;
  for (size_t k = 0; k < s.bonds.size(); ++k) {
    const double ri = s.radius_m[s.bonds.host[k]], rj = s.radius_m[s.bonds.asperity[k]];
    const BondGeometry g = bond_geometry(law, ri, rj);
    const double r = std::min(ri, rj);
    const double kc = pair_normal_stiffness(model.law, ri, rj);
    const double kb = std::max(law.normal_stiffness_pa_m, law.shear_stiffness_pa_m) * g.area_m2 *
                      std::max(1.0, g.radius_m * g.radius_m / (0.8 * r * r));
    const double free_step = r * std::sqrt(model.density_kg_m3 / model.law.young_pa);
    dt = std::min(dt, free_step * std::sqrt(model.law.young_pa * r / (kc + kb)));
  }
  return dt;
}

}  // namespace demcal
