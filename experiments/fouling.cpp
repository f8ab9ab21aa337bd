#include "fouling.hpp"
#include "vec3.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

namespace demcal {

namespace {
constexpr int kMaxInsertionTries = 2000;
}  // namespace

double fines_for_vci(double vci, double void_volume_m3, double porosity, double fine_diameter_m, double spread) {
  const double mean_volume = kPi / 6.0 * fine_diameter_m * fine_diameter_m * fine_diameter_m * (1.0 + spread * spread);
  return vci * void_volume_m3 * (1.0 - porosity) / mean_volume;
}

double vci_of_fines(double fines_solid_volume_m3, double void_volume_m3, double porosity) {
  return fines_solid_volume_m3 / (1.0 - porosity) / void_volume_m3;
}

double vci_from_masses(double e_f, double e_b, double g_b, double g_f, double m_f, double m_b) {
  return (1.0 + e_f) / e_b * (g_b / g_f) * (m_f / m_b);
}

FoulingResult insert_fines(const TriaxialSpec& spec, uint64_t seed, const Model& skeleton, State& s) {
  const FoulingSpec& f = spec.fouling;
  FoulingResult out;
  out.model = skeleton;
  Model& model = out.model;
  out.first_fine = s.size();
  out.void_volume_m3 = s.walls.volume() - s.solid_volume_m3;
  const double d_f = f.fine_diameter_m(spec.sizes.diameter_m);
  const size_t count = static_cast<size_t>(
      std::llround(fines_for_vci(f.vci, out.void_volume_m3, f.porosity, d_f, f.diameter_spread)));
  Rng rng(seed, RngStream::fines);
  std::vector<double> radius(count);
  for (double& r : radius) r = 0.5 * d_f * (1.0 + f.diameter_spread * (2.0 * rng.uniform() - 1.0));
  // Largest first: random sequential addition jams later that way.
  std::sort(radius.begin(), radius.end(), std::greater<double>());
  std::vector<double> inserted(radius);
  for (double& r : inserted) r *= f.insertion_radius_factor;

  Vec3 lo, hi;
  for (int a = 0; a < 3; ++a) lo[a] = s.walls.position_m[2 * a], hi[a] = s.walls.position_m[2 * a + 1];
  if (f.placement == "bottom") hi.z = lo.z + f.vci * s.walls.length(2);
  const std::vector<Vec3> centre = place_in_voids(s, inserted, lo, hi, rng, kMaxInsertionTries);
  if (centre.size() < count) {
    double placed_volume = 0;
    for (size_t k = 0; k < centre.size(); ++k) placed_volume += sphere_mass(radius[k], spec.density_kg_m3).volume_m3;
    std::ostringstream m;
    m.precision(3);
    m << spec.source << ": key 'fouling.vci' = " << f.vci << ": random insertion jammed after " << centre.size() << " of " << count
      << " fines (seed " << seed << "), at VCI " << vci_of_fines(placed_volume, out.void_volume_m3, f.porosity)
      << " of this skeleton's voids; lower fouling.insertion_radius_factor (now " << f.insertion_radius_factor
      << ") so that they go in small and grow, or lower fouling.vci";
    throw SampleError(m.str());
  }

  // Appended in Morton order over cells a fine wide, at rest, with their full-size masses.
  const std::vector<size_t> order = morton_order(centre, lo, d_f);
  double solid = 0, sum_d = 0, rmin = INFINITY;
  const double density = f.density_kg_m3 * f.density_scale;
  // Fines of their own material are class 1 (engine/model.hpp); otherwise the single-material path.
  ContactLaw fine_law = model.law;
  if (fines_have_own_contact_material(spec) && count) {
    for (const ContactLawParameter& p : contact_law_info(model.law.kind).parameters) fine_law.*p.member = f.material.*p.member;
    model.extra_materials = {ExtraMaterial{fine_law, std::tan(f.friction_deg * kPi / 180.0)}};
    s.material_class.assign(s.size(), 0);
  }
  for (size_t k : order) {
    const SphereMass mass = sphere_mass(radius[k], density);
    const size_t i = s.add_sphere(inserted[k], mass.inv_mass, mass.inv_inertia, centre[k]);
    if (!s.material_class.empty()) s.material_class[i] = 1;
    out.full_radius_m.push_back(radius[k]);
    solid += mass.volume_m3;
    sum_d += 2.0 * radius[k];
    rmin = std::min(rmin, radius[k]);
  }
  s.solid_volume_m3 += solid;
  out.fines = count;
  out.vci = vci_of_fines(solid, out.void_volume_m3, f.porosity);
  out.fine_mean_diameter_m = count ? sum_d / static_cast<double>(count) : 0.0;

  // The fines' own time step, with their material and density scale: dt ~ R sqrt(rho / E), so an
  // equivalent radius R sqrt(scale) at their unscaled density gives it.
  if (count) {
    const double fine_dt = spec.timestep_factor * critical_time_step(fine_law, {rmin * std::sqrt(f.density_scale)}, f.density_kg_m3);
    model.dt_s = std::min(model.dt_s, fine_dt);
    // The skin follows the mean diameter of every sphere at full size, as build_model's does.
    double all_d = sum_d;
    for (size_t i = 0; i < out.first_fine; ++i) all_d += 2.0 * s.radius_m[i];
    model.skin_m = spec.verlet_skin_factor * all_d / static_cast<double>(s.size());
  }
  s.neighbors = NeighborList{};  // the list is rebuilt for the new spheres at the next step
  return out;
}

namespace {
double max_displacement_since_build(const State& s) {
  double m2 = 0;
  for (size_t i = 0; i < s.size(); ++i) m2 = std::max(m2, norm2(s.position_m[i] - s.neighbors.position_at_build[i]));
  return std::sqrt(m2);
}
}  // namespace

std::string relax_fouled_sample(const TriaxialSpec& spec, const Model& model, State& s, const FoulingResult& fines,
                                const ProgressFn& progress) {
  const FoulingSpec& f = spec.fouling;
  s.friction_tan = std::tan(spec.friction_deg * kPi / 180.0);
  s.rolling_friction = spec.rolling_friction;
  for (int k = 0; k < 6; ++k) {
    s.walls.mode[k] = WallMode::stress_servo;
    s.walls.target_stress_pa[k] = spec.confining_pa;
  }
  if (f.insertion_radius_factor < 1.0) {
    // Growth: radii from g r to r over G steps. A Verlet list is valid while two spheres cannot have
    // closed by more than the skin: their displacements and their growth since the list was built.
    const long steps = f.growth_steps;
    const double g = f.insertion_radius_factor;
    double rmax = 0;
    for (double r : fines.full_radius_m) rmax = std::max(rmax, r);
    long built_at = 0, builds = -1;
    for (long k = 1; k <= steps; ++k) {
      const double factor = k == steps ? 1.0 : g + (1.0 - g) * static_cast<double>(k) / static_cast<double>(steps);
      for (size_t m = 0; m < fines.full_radius_m.size(); ++m) s.radius_m[fines.first_fine + m] = fines.full_radius_m[m] * factor;
      if (s.neighbors.builds != builds) builds = s.neighbors.builds, built_at = k - 1;
      const double grown = (1.0 - g) * rmax * static_cast<double>(k - built_at) / static_cast<double>(steps);
      if (!s.neighbors.position_at_build.empty() &&
          2.0 * max_displacement_since_build(s) + 2.0 * grown > 0.9 * model.skin_m) {
        build_neighbors(model, s);
        builds = s.neighbors.builds, built_at = k;
      }
      step(model, s, false);
      if (k % 1000 == 0) {
        const std::string bad = check_state(s);
        if (!bad.empty()) return bad + " while the fines grew";
        if (progress) progress({.phase = "fouling", .step = s.step});
      }
    }
  }
  const long max_steps = s.step + (spec.max_compression_steps > 0 ? spec.max_compression_steps : 2000000);
  return servo_until_stable(spec, model, s, max_steps, "relaxation after fouling", progress);
}

}  // namespace demcal
