// Measurements on a State.
#include "engine.hpp"

namespace demcal {

namespace {
bool free_sphere(const State& s, size_t i) { return s.clump_of.empty() || s.clump_of[i] < 0; }
// Fixed spheres (zero inverse mass) are not bodies that move: no momentum, no energy.
bool moving_sphere(const State& s, size_t i) { return free_sphere(s, i) && s.inv_mass[i] != 0.0; }
}  // namespace

// Per body: a clump's resultant is the sum over its members (their own resultants include the
// forces that hold the clump together).
double unbalanced_force_ratio(const State& s) {
  const long contacts = s.stats.contacts_pp + s.stats.contacts_pw;
  if (contacts == 0 || s.size() == 0) return INFINITY;
  double sum = 0;
  size_t bodies = s.clumps.size();
  for (size_t i = 0; i < s.size(); ++i)
    if (free_sphere(s, i)) sum += norm(s.force_n[i]), ++bodies;
  for (size_t k = 0; k < s.clumps.size(); ++k) {
    Vec3 f{};
    for (uint32_t m = s.clumps.member_start[k]; m < s.clumps.member_start[k + 1]; ++m) f += s.force_n[s.clumps.member[m]];
    sum += norm(f);
  }
  const double mean_resultant = sum / static_cast<double>(bodies);
  const double mean_contact = s.stats.sum_contact_force_n / static_cast<double>(contacts);
  return mean_resultant / mean_contact;
}

double coordination_number(const State& s) {
  return s.size() ? 2.0 * static_cast<double>(s.stats.contacts_pp) / static_cast<double>(s.size()) : 0.0;
}

double void_ratio(const State& s) { return (s.walls.volume() - s.solid_volume_m3) / s.solid_volume_m3; }

double kinetic_energy_j(const State& s) {
  double e = 0;
  for (size_t i = 0; i < s.size(); ++i)
    if (moving_sphere(s, i))
      e += 0.5 * norm2(s.velocity_m_s[i]) / s.inv_mass[i] + 0.5 * norm2(s.angular_velocity[i]) / s.inv_inertia[i];
  for (size_t k = 0; k < s.clumps.size(); ++k)
    e += 0.5 * norm2(s.clumps.velocity_m_s[k]) / s.clumps.inv_mass[k] + s.clumps.rotation[k].kinetic_energy();
  return e;
}

double translational_kinetic_energy_j(const State& s) {
  double e = 0;
  for (size_t i = 0; i < s.size(); ++i)
    if (moving_sphere(s, i)) e += 0.5 * norm2(s.velocity_m_s[i]) / s.inv_mass[i];
  for (size_t k = 0; k < s.clumps.size(); ++k) e += 0.5 * norm2(s.clumps.velocity_m_s[k]) / s.clumps.inv_mass[k];
  return e;
}

Vec3 total_momentum(const State& s) {
  Vec3 p{};
  for (size_t i = 0; i < s.size(); ++i)
    if (moving_sphere(s, i)) p += (1.0 / s.inv_mass[i]) * s.velocity_m_s[i];
  for (size_t k = 0; k < s.clumps.size(); ++k) p += (1.0 / s.clumps.inv_mass[k]) * s.clumps.velocity_m_s[k];
  return p;
}

Vec3 total_angular_momentum(const State& s) {
  Vec3 l{};
  for (size_t i = 0; i < s.size(); ++i)
    if (moving_sphere(s, i))
      l += (1.0 / s.inv_inertia[i]) * s.angular_velocity[i] + (1.0 / s.inv_mass[i]) * cross(s.position_m[i], s.velocity_m_s[i]);
  for (size_t k = 0; k < s.clumps.size(); ++k)
    l += s.clumps.rotation[k].momentum_world() +
         (1.0 / s.clumps.inv_mass[k]) * cross(s.clumps.position_m[k], s.clumps.velocity_m_s[k]);
  return l;
}

}  // namespace demcal
