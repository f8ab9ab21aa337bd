#include "sample.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

namespace demcal {

namespace {

// Bonds far stiffer than the contacts make a run that cannot finish: refused before it starts.
void refuse_stiff_bonds(const TriaxialSpec& spec, double contact_dt, double dt) {
  const double ratio = contact_dt / dt;
  if (ratio <= kMaxBondTimeStepRatio) return;
  const double shear_steps = -std::log(1.0 - spec.final_axial_strain) / spec.strain_rate_per_s / dt;
  std::ostringstream m;
  m.precision(3);
  m << spec.source << ": the asperity bonds (bonds.normal_stiffness_pa_m = " << spec.bonds.normal_stiffness_pa_m
    << ", bonds.shear_stiffness_pa_m = " << spec.bonds.shear_stiffness_pa_m << " Pa/m) are so much stiffer than the contacts "
    << "(material.young_pa = " << spec.material.young_pa << " Pa at these grain sizes) that they cut the time step " << ratio
    << " times, to " << dt << " s: a triaxial test's shearing alone would take " << shear_steps << " steps. Lower the bond "
    << "stiffnesses (by about " << ratio * ratio / (kMaxBondTimeStepRatio * kMaxBondTimeStepRatio)
    << " times keeps the time step within " << kMaxBondTimeStepRatio << " times the contacts'), or raise "
    << "material.young_pa, or scale the grains (sample.diameter_m) as the bonds were calibrated for";
  throw SampleError(m.str());
}

// A constant rolling spring (rolling_convention "yade_mindlin") is not scaled to the contacts, so it
// can be stiffer than the time step allows: refused when one spring on the smallest sphere would
// turn it through more than a radian per step (omega dt > 1; leapfrog is unstable past 2).
void refuse_stiff_rolling_spring(const TriaxialSpec& spec, const Model& m, const std::vector<double>& radii) {
  if (!m.law.rolling_at_walls()) return;
  const double r = *std::min_element(radii.begin(), radii.end());
  const double inertia = 1.0 / sphere_mass(r, spec.density_kg_m3).inv_inertia;
  const double kr = m.law.rolling_stiffness_nm_per_rad;
  if (std::sqrt(inertia / kr) >= m.dt_s) return;
  std::ostringstream msg;
  msg.precision(3);
  msg << spec.source << ": key 'material.rolling_stiffness_nm_per_rad' = " << kr << ": a rolling spring that stiff turns the "
      << "smallest sphere (radius " << r << " m, inertia " << inertia << " kg m2) through more than a radian per time step ("
      << m.dt_s << " s); set it at most " << inertia / (m.dt_s * m.dt_s) << " N m/rad, or lower numerics.timestep_factor";
  throw SampleError(msg.str());
}

}  // namespace

Model build_model(const TriaxialSpec& spec, const std::vector<double>& radii) {
  Model m;
  m.law.kind = spec.contact_law;
  for (const ContactLawParameter& p : contact_law_info(spec.contact_law).parameters) m.law.*p.member = spec.material.*p.member;
  // A spring whose limit is 0 in both phases carries no moment: the law then has no rolling at all.
  const bool rolling_limit = spec.rolling_friction > 0 || spec.compaction_rolling_friction > 0;
  m.law.rolling_convention = spec.rolling;
  m.law.rolling_stiffness = rolling_limit ? spec.rolling_stiffness : 0.0;
  m.law.rolling_stiffness_nm_per_rad = rolling_limit ? spec.rolling_stiffness_nm_per_rad : 0.0;
  m.density_kg_m3 = spec.density_kg_m3;
  m.damping = spec.damping;
  m.servo = spec.servo;
  m.bond = spec.bonds;
  m.dt_s = spec.timestep_factor * critical_time_step(m.law, radii, spec.density_kg_m3);
  refuse_stiff_rolling_spring(spec, m, radii);
  double mean_d = 0;
  for (double r : radii) mean_d += 2.0 * r;
  mean_d /= static_cast<double>(radii.size());
  m.skin_m = spec.verlet_skin_factor * mean_d;
  return m;
}

double cloud_inflation(const TriaxialSpec& spec) {
  if (spec.shape != "clump" || spec.clump_placement != "insert") return 1.0;
  double inflation = 0;  // the library's widest reach, over the equal-volume radius
  for (size_t t = 0; t < spec.clumps.size(); ++t) {
    const ClumpTemplate& shape = spec.clumps.shapes[t];
    const ClumpMassProperties& props = spec.clumps.properties[t];
    double reach = 0;
    for (size_t k = 0; k < shape.radius_m.size(); ++k)
      reach = std::max(reach, norm(shape.centre_m[k] - props.centroid_m) + shape.radius_m[k]);
    const double volume = props.volume_m3 + asperity_volume_m3(shape);
    inflation = std::max(inflation, reach / std::cbrt(3.0 * volume / (4.0 * kPi)));
  }
  return inflation;
}

std::vector<uint32_t> grain_templates(const TriaxialSpec& spec, const std::vector<double>& grain_radii, uint64_t seed) {
  std::vector<uint32_t> out(grain_radii.size(), 0);
  const size_t library = spec.clumps.size();
  if (library <= 1) return out;
  if (spec.clump_choice == "random") {
    Rng rng(seed, RngStream::templates);
    for (uint32_t& t : out) t = static_cast<uint32_t>(std::min<double>(library - 1, std::floor(rng.uniform() * library)));
    return out;
  }
  std::vector<double> own_diameter(library);  // each template's equal-volume diameter, in its file's units
  for (size_t t = 0; t < library; ++t)
    own_diameter[t] = std::cbrt(6.0 * (spec.clumps.properties[t].volume_m3 + asperity_volume_m3(spec.clumps.shapes[t])) /
                                kPi);
  for (size_t k = 0; k < grain_radii.size(); ++k) {
    double best = INFINITY;
    for (size_t t = 0; t < library; ++t) {
      const double distance = std::abs(std::log(2.0 * grain_radii[k] / own_diameter[t]));
      if (distance < best) best = distance, out[k] = static_cast<uint32_t>(t);
    }
  }
  return out;
}

State state_from_cloud(const TriaxialSpec& spec, const std::vector<double>& grain_radii, Cloud cloud, double inflation,
                       uint64_t seed, Model& model, const std::vector<Quaternion>* orientations,
                       const std::vector<uint32_t>* templates) {
  model = build_model(spec, grain_radii);
  if (spec.shape != "clump") return make_state(model, cloud);
  for (double& r : cloud.radius_m) r /= inflation;  // back to the grains' equal-volume radii
  // The time step and skin follow the member spheres, which are smaller than the grains.
  Rng orientation_rng(seed, RngStream::shuffle);
  const std::vector<uint32_t> chosen = templates ? *templates : grain_templates(spec, cloud.radius_m, seed);
  State s = make_clump_state(model, cloud, spec.clumps, chosen, orientation_rng, orientations);
  model = build_model(spec, s.radius_m);
  // Asperities are held by their bonds as well as their contacts: a stiffer, lighter oscillator.
  if (s.bonds.size()) {
    const double contact_dt = model.dt_s;
    model.dt_s = std::min(contact_dt, spec.timestep_factor * bond_time_step(model, s));
    refuse_stiff_bonds(spec, contact_dt, model.dt_s);
  }
  build_neighbors(model, s);
  return s;
}

State grains_in_box(const TriaxialSpec& spec, const std::vector<double>& radii, Vec3 box_m, Vec3 offset_m, uint64_t seed,
                    Model& model, const std::string& what, const std::string& remedy) {
  if (spec.height_ratio != 1.0)
    throw SampleError(spec.source + ": key 'sample.height_ratio': set to " + std::to_string(spec.height_ratio) + ", but " +
                      what + " is built in its own box (the height ratio shapes the triaxial cell only)");
  const bool clumps = spec.shape == "clump";
  Rng cloud_rng(seed, RngStream::cloud);
  const std::vector<uint32_t> templates = grain_templates(spec, radii, seed);
  BoxCloud box;
  try {
    box = random_box_cloud(radii, box_m, clumps ? &spec.clumps : nullptr, clumps ? &templates : nullptr, cloud_rng);
  } catch (const std::runtime_error& e) {
    throw SampleError(spec.source + ": cannot build " + what + " (seed " + std::to_string(seed) + "): " + e.what() + " (" +
                      remedy + ")");
  }
  Cloud cloud;
  cloud.radius_m = box.radius_m;
  for (const Vec3& p : box.centre_m) cloud.centre_m.push_back(offset_m + p);
  cloud.box_m = box_m;  // the box the walls first close on; the caller sets its own
  return state_from_cloud(spec, radii, std::move(cloud), 1.0, seed, model, clumps ? &box.orientation : nullptr,
                          clumps ? &box.template_of : nullptr);
}

State prepare_sample(const TriaxialSpec& spec, uint64_t seed, Model& model) {
  Rng size_rng(seed, RngStream::sizes);
  const std::vector<double> radii = sample_radii(spec.sizes, static_cast<size_t>(spec.particles), size_rng);
  const double inflation = cloud_inflation(spec);
  std::vector<double> bounding(radii);
  for (double& r : bounding) r *= inflation;
  Rng cloud_rng(seed, RngStream::cloud);
  Cloud cloud;
  try {
    cloud = random_cloud(bounding, spec.initial_solid_fraction, cloud_rng, spec.height_ratio);
  } catch (const std::runtime_error& e) {
    std::string why = spec.source + ": cannot build the sample (seed " + std::to_string(seed) + "): " + e.what();
    if (inflation > 1.0)
      why += " (with sample.clump_placement = \"insert\" each clump takes a sphere " + std::to_string(inflation) +
             " times its equal-volume one: lower sample.initial_solid_fraction or use more sample.particles)";
    throw SampleError(why);
  }
  return state_from_cloud(spec, radii, std::move(cloud), inflation, seed, model);
}

}  // namespace demcal
