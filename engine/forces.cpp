// Force stage: particle-particle contacts over the Verlet list, then particle-wall contacts.
#include <cmath>

#include "contact_linear.hpp"
#include "contact_rolling.hpp"
#include "engine.hpp"

namespace demcal {

void compute_forces(const Model& model, State& s, bool with_stats) {
  const size_t n = s.size();
  const LinearLaw& law = model.law;
  const double dt = model.dt_s;
  const double tan_phi = s.friction_tan;
  Vec3* force = s.force_n.data();
  Vec3* torque = s.torque_nm.data();
  const Vec3* pos = s.position_m.data();
  const Vec3* vel = s.velocity_m_s.data();
  const Vec3* ang = s.angular_velocity.data();
  const double* rad = s.radius_m.data();
  const uint32_t* start = s.neighbors.row_start.data();
  const uint32_t* partner = s.neighbors.partner.data();
  Vec3* shear = s.neighbors.shear_force_n.data();
  // Rolling resistance is on when the list carries its history (build_neighbors allocates it for
  // a law with rolling stiffness); without it this loop is the plain linear law, bit for bit.
  Vec3* rolling = s.neighbors.rolling_moment_nm.empty() ? nullptr : s.neighbors.rolling_moment_nm.data();
  const double eta = s.rolling_friction;

  for (size_t i = 0; i < n; ++i) force[i] = Vec3{}, torque[i] = Vec3{};
  double sum_contact_force = 0;
  long contacts_pp = 0, contacts_pw = 0;

  // Walls: frictionless planes, normal force only, kn = E R. Done in the same pass as the pairs,
  // while particle i is in registers, rather than in a second sweep over all particles.
  Walls& w = s.walls;
  double wall_force[6] = {0, 0, 0, 0, 0, 0}, wall_k[6] = {0, 0, 0, 0, 0, 0};
  double wall_lo[3], wall_hi[3];
  for (int a = 0; a < 3; ++a) wall_lo[a] = w.position_m[2 * a], wall_hi[a] = w.position_m[2 * a + 1];

  for (size_t i = 0; i < n; ++i) {
    const Vec3 pi = pos[i], vi = vel[i], wi = ang[i];
    const double ri = rad[i];
    Vec3 fi{}, ti{};
    for (uint32_t k = start[i]; k < start[i + 1]; ++k) {
      const uint32_t j = partner[k];
      const Vec3 d = pos[j] - pi;
      const double rr = ri + rad[j];
      const double dist2 = norm2(d);
      if (dist2 >= rr * rr) {
        // The contact is lost; a new one starts with no tangential spring. Written only when
        // needed, so that the many listed pairs that do not touch cost no store.
        if (shear[k].x != 0.0 || shear[k].y != 0.0 || shear[k].z != 0.0) shear[k] = Vec3{};
        if (rolling) rolling[k] = Vec3{};
        continue;
      }
      const double dist = std::sqrt(dist2);
      const PairResult c = linear_pair_force(law, tan_phi, dt, ri, rad[j], d, dist, vi, vel[j], wi, ang[j], shear[k]);
      fi += c.force_on_i;
      ti += c.torque_i;
      force[j] -= c.force_on_i;
      torque[j] += c.torque_j;
      if (rolling) {
        update_rolling_moment(law, eta, dt, ri, rad[j], (1.0 / dist) * d, c.normal_force_n, wi, ang[j], rolling[k]);
        ti += rolling[k];
        torque[j] -= rolling[k];
      }
      if (with_stats) {
        sum_contact_force += std::sqrt(c.normal_force_n * c.normal_force_n + norm2(shear[k]));
        ++contacts_pp;
      }
    }
    // Spheres marked wall-free (a heap's floor carpet, which reaches beyond the side walls) meet none.
    const bool meets_walls = s.wall_free.empty() || !s.wall_free[i];
    for (int a = 0; a < 3 && meets_walls; ++a) {
      const double gap_lo = pi[a] - wall_lo[a];
      const double gap_hi = wall_hi[a] - pi[a];
      if (gap_lo < ri) {
        const double k = wall_normal_stiffness(law, ri);
        const double f = k * (ri - gap_lo);
        fi[a] += f;
        wall_force[2 * a] += f;
        wall_k[2 * a] += k;
        if (with_stats) sum_contact_force += f, ++contacts_pw;
      }
      if (gap_hi < ri) {
        const double k = wall_normal_stiffness(law, ri);
        const double f = k * (ri - gap_hi);
        fi[a] -= f;
        wall_force[2 * a + 1] += f;
        wall_k[2 * a + 1] += k;
        if (with_stats) sum_contact_force += f, ++contacts_pw;
      }
    }
    force[i] += fi;
    torque[i] += ti;
  }

  if (s.bonds.size()) add_bond_forces(model, s);
  for (int k = 0; k < 6; ++k) w.force_n[k] = wall_force[k], w.contact_stiffness[k] = wall_k[k];
  if (with_stats) {
    s.stats.sum_contact_force_n = sum_contact_force;
    s.stats.contacts_pp = contacts_pp;
    s.stats.contacts_pw = contacts_pw;
  }
}

}  // namespace demcal
