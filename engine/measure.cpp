// Measurements on a State.
#include "engine.hpp"

namespace demcal {

double unbalanced_force_ratio(const State& s) {
  const long contacts = s.stats.contacts_pp + s.stats.contacts_pw;
  if (contacts == 0 || s.size() == 0) return INFINITY;
  double sum = 0;
  for (const Vec3& f : s.force_n) sum += norm(f);
  const double mean_resultant = sum / static_cast<double>(s.size());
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
    e += 0.5 * norm2(s.velocity_m_s[i]) / s.inv_mass[i] + 0.5 * norm2(s.angular_velocity[i]) / s.inv_inertia[i];
  return e;
}

Vec3 total_momentum(const State& s) {
  Vec3 p{};
  for (size_t i = 0; i < s.size(); ++i) p += (1.0 / s.inv_mass[i]) * s.velocity_m_s[i];
  return p;
}

}  // namespace demcal
