// Force stage: particle-particle contacts over the Verlet list, then particle-wall contacts, in one
// pass per particle (measured faster than two sweeps, commit 8d24125). The loop is written once and
// instantiated per contact law (contact_law.hpp); the switch at the bottom is the only place that
// names the laws.
#include <cmath>

#include "contact_hertz_mindlin.hpp"
#include "contact_linear.hpp"
#include "contact_rolling.hpp"
#include "engine.hpp"

namespace demcal {

namespace {

// Walls: frictionless planes, normal force only, from the law's wall function. Done while particle
// i is in registers. Sums each wall's force and tangent stiffness (for the servo).
template <class Law>
void wall_contacts(const Law& law, double ri, Vec3 pi, const double* wall_lo, const double* wall_hi, Vec3& fi,
                   double* wall_force, double* wall_k, double& sum_contact_force, long& contacts_pw, bool with_stats) {
  for (int w = 0; w < 6; ++w) {
    const int a = w / 2;
    const double gap = w % 2 == 0 ? pi[a] - wall_lo[a] : wall_hi[a] - pi[a];
    if (gap >= ri) continue;
    const WallContact c = law.wall(ri, ri - gap);
    fi[a] += w % 2 == 0 ? c.force_n : -c.force_n;  // the low wall pushes along +axis, the high one along -axis
    wall_force[w] += c.force_n;
    wall_k[w] += c.stiffness_n_m;
    if (with_stats) sum_contact_force += c.force_n, ++contacts_pw;
  }
}

template <class Law>
void contact_pass(const Law& law, const Model& model, State& s, bool with_stats) {
  const size_t n = s.size();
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
  // build_neighbors carries a rolling moment per pair when the law has rolling stiffness.
  Vec3* rolling = model.law.rolling() ? s.neighbors.rolling_moment_nm.data() : nullptr;
  const double eta = s.rolling_friction;

  for (size_t i = 0; i < n; ++i) force[i] = Vec3{}, torque[i] = Vec3{};
  double sum_contact_force = 0;
  long contacts_pp = 0, contacts_pw = 0;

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
      const PairResult c = law.pair(tan_phi, dt, ri, rad[j], d, dist, vi, vel[j], wi, ang[j], shear[k]);
      fi += c.force_on_i;
      ti += c.torque_i;
      force[j] -= c.force_on_i;
      torque[j] += c.torque_j;
      if (rolling) {
        update_rolling_moment(model.law, eta, dt, ri, rad[j], (1.0 / dist) * d, c.normal_force_n, wi, ang[j], rolling[k]);
        ti += rolling[k];
        torque[j] -= rolling[k];
      }
      if (with_stats) {
        sum_contact_force += std::sqrt(c.normal_force_n * c.normal_force_n + norm2(shear[k]));
        ++contacts_pp;
      }
    }
    // Spheres marked wall-free (a heap's floor carpet, which reaches beyond the side walls) meet none.
    if (s.wall_free.empty() || !s.wall_free[i])
      wall_contacts(law, ri, pi, wall_lo, wall_hi, fi, wall_force, wall_k, sum_contact_force, contacts_pw, with_stats);
    force[i] += fi;
    torque[i] += ti;
  }

  for (int k = 0; k < 6; ++k) w.force_n[k] = wall_force[k], w.contact_stiffness[k] = wall_k[k];
  if (with_stats) {
    s.stats.sum_contact_force_n = sum_contact_force;
    s.stats.contacts_pp = contacts_pp;
    s.stats.contacts_pw = contacts_pw;
  }
}

}  // namespace

void compute_forces(const Model& model, State& s, bool with_stats) {
  switch (model.law.kind) {
    case ContactLawKind::linear:
      contact_pass(LinearContact(model.law), model, s, with_stats);
      break;
    case ContactLawKind::hertz_mindlin:
      contact_pass(HertzMindlinContact(model.law), model, s, with_stats);
      break;
  }
}

}  // namespace demcal
