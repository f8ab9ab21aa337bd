#include "triaxial.hpp"

#include "fouling.hpp"
#include "vec3.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <sstream>

namespace demcal {

namespace {

double tan_deg(double deg) { return std::tan(deg * kPi / 180.0); }

using Clock = std::chrono::steady_clock;
double since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

double mean_stress(const Walls& w, int first, int last) {
  double s = 0;
  for (int k = first; k <= last; ++k) s += w.stress_pa(k);
  return s / (last - first + 1);
}

CurveRow measure_row(const State& s, double h0, double v0) {
  CurveRow r;
  const Walls& w = s.walls;
  r.axial_strain = (h0 - w.length(2)) / h0;
  r.volumetric_strain = (v0 - w.volume()) / v0;
  r.sigma1_pa = mean_stress(w, 4, 5);
  r.sigma3_pa = mean_stress(w, 0, 3);
  r.q_pa = r.sigma1_pa - r.sigma3_pa;
  r.p_pa = (r.sigma1_pa + 2.0 * r.sigma3_pa) / 3.0;
  const double sum = r.sigma1_pa + r.sigma3_pa;
  r.phi_mob_deg = sum > 0 ? std::asin(std::clamp(r.q_pa / sum, -1.0, 1.0)) * 180.0 / kPi : 0.0;
  r.void_ratio = void_ratio(s);
  r.coordination = coordination_number(s);
  r.unbalanced_ratio = unbalanced_force_ratio(s);
  r.broken_bond_fraction = s.bonds.broken_fraction();
  return r;
}

// What a numerical failure most likely means, and the keys that control it, after the failure itself.
std::string explain_failure(const std::string& what, const TriaxialSpec& spec) {
  std::ostringstream m;
  m.precision(3);
  m << what << ". ";
  if (what.find("did not converge") != std::string::npos) {
    m << "Likely cause: the servo walls cannot bring this sample to rest within the step budget (a loose cloud, "
         "a tight criterion, or a servo that overshoots). Keys: triaxial.max_compression_steps (now "
      << spec.max_compression_steps << ", 0 = automatic), triaxial.stability_criterion (now " << spec.stability_criterion
      << "), triaxial.stress_tolerance (now " << spec.stress_tolerance << "), servo.stress_damping (now "
      << spec.servo.stress_damping << "), servo.max_wall_speed_m_s (now " << spec.servo.max_wall_speed_m_s << ")";
  } else if (what.find("did not reach") != std::string::npos) {
    m << "Likely cause: the axial walls were held back (a blocked servo, or a strain rate too small for the step budget). "
         "Keys: triaxial.strain_rate_per_s (now "
      << spec.strain_rate_per_s << "), servo.strain_damping (now " << spec.servo.strain_damping << ")";
  } else {
    m << "Likely cause: the time step is too long for the stiffest contact or bond, or the walls move faster than "
         "the grains can follow, so overlaps blow up. Keys: numerics.timestep_factor (now "
      << spec.timestep_factor << "; try half), servo.max_wall_speed_m_s (now " << spec.servo.max_wall_speed_m_s
      << "), triaxial.strain_rate_per_s (now " << spec.strain_rate_per_s << "), sample.initial_solid_fraction (now "
      << spec.initial_solid_fraction << ": a denser cloud starts with larger overlaps)";
  }
  return m.str();
}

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

std::string compress_isotropically(const TriaxialSpec& spec, const Model& model, State& s, const ProgressFn& progress) {
  s.friction_tan = tan_deg(spec.compaction_friction_deg);
  s.rolling_friction = spec.compaction_rolling_friction;
  // Automatic cap: the walls close the cloud at up to ~max speed; allow that time many times
  // over plus a generous settling budget before calling the servo stuck.
  long max_steps = spec.max_compression_steps;
  if (max_steps == 0) {
    const double side = s.walls.length(0);
    const double closing_steps = side / std::max(spec.servo.max_wall_speed_m_s, 1e-12) / model.dt_s;
    max_steps = static_cast<long>(std::min(2e8, 20.0 * closing_steps + 2e6));
  }
  return servo_until_stable(spec, model, s, max_steps, "isotropic compression", progress);
}

std::string servo_until_stable(const TriaxialSpec& spec, const Model& model, State& s, long max_steps, const char* phase,
                               const ProgressFn& progress) {
  for (int k = 0; k < 6; ++k) {
    s.walls.mode[k] = WallMode::stress_servo;
    s.walls.target_stress_pa[k] = spec.confining_pa;
  }
  const long interval = spec.check_interval_steps;
  const long first_step = s.step;
  const char* progress_phase = std::string(phase) == "isotropic compression" ? "compression" : "fouling";
  const auto t_phase = Clock::now();
  for (;;) {
    const bool check = (s.step + 1) % interval == 0;
    step(model, s, check);
    if (!check) continue;
    const std::string bad = check_state(s);
    if (!bad.empty()) return bad + " during " + phase;
    const double unbalanced = unbalanced_force_ratio(s);
    bool walls_ok = true;
    for (int k = 0; k < 6; ++k)
      walls_ok = walls_ok && std::abs(s.walls.stress_pa(k) - spec.confining_pa) <= spec.stress_tolerance * spec.confining_pa;
    if (walls_ok && unbalanced < spec.stability_criterion) return {};
    if (s.step >= max_steps) {
      std::ostringstream m;
      m << phase << " did not converge in " << max_steps - first_step << " steps (unbalanced " << unbalanced << ", wall stresses";
      for (int k = 0; k < 6; ++k) m << " " << s.walls.stress_pa(k);
      m << " Pa)";
      return m.str();
    }
    if (progress && s.step % (interval * 10) == 0) {
      const double el = since(t_phase);
      progress({.phase = progress_phase, .step = s.step, .steps_per_s = (s.step - first_step) / std::max(el, 1e-9), .unbalanced = unbalanced});
    }
  }
}

std::string relative_density_refusal(const TriaxialSpec& spec) {
  if (!(spec.relative_density > 0)) return "";
  return spec.source + ": key 'triaxial.relative_density': a target relative density is resolved into a compaction friction over "
                       "a set of seeds, by `demcal sweep`, `calibrate`, `predict` or `calibrate-density`; a single run, a replication or a cell-size study needs "
                       "triaxial.compaction_friction_deg (the one calibrate-density finds) with relative_density = 0";
}

std::string shear_triaxially(const TriaxialSpec& spec, const Model& model, State& s, TriaxialResult& res,
                             const ProgressFn& progress, const ShearObserver& observer) {
  s.friction_tan = tan_deg(spec.friction_deg);  // existing springs are capped at the next step
  s.rolling_friction = spec.rolling_friction;
  const double h0 = s.walls.length(2), v0 = s.walls.volume();
  for (int k = 0; k < 4; ++k) {
    s.walls.mode[k] = WallMode::stress_servo;
    s.walls.target_stress_pa[k] = spec.confining_pa;
  }
  s.walls.mode[4] = s.walls.mode[5] = WallMode::strain_rate;
  s.walls.axial_strain_rate_per_s = spec.strain_rate_per_s;

  const double final_true_strain = -std::log(1.0 - spec.final_axial_strain);
  const long expected_steps = static_cast<long>(final_true_strain / spec.strain_rate_per_s / model.dt_s);
  const long max_shear_steps = 2 * expected_steps + 100000;
  const long shear_start = s.step;
  const long builds_start = s.neighbors.builds;
  const auto t_phase = Clock::now();
  res.curve.push_back(measure_row(s, h0, v0));
  res.curve.back().axial_strain = 0.0;  // strains are zero by definition here
  res.curve.back().volumetric_strain = 0.0;
  if (observer) observer(model, s, res.curve.back());
  double next_row = spec.curve_strain_step;
  bool row_due = false;
  for (;;) {
    step(model, s, row_due);
    const double strain = (h0 - s.walls.length(2)) / h0;
    if (row_due) {
      res.curve.push_back(measure_row(s, h0, v0));
      row_due = false;
      if (observer) observer(model, s, res.curve.back());
      while (next_row <= strain) next_row += spec.curve_strain_step;
      const std::string bad = check_state(s);
      if (!bad.empty()) return bad + " during shearing";
      if (!std::isfinite(res.curve.back().q_pa)) return "non-finite stress during shearing";
      if (strain >= spec.final_axial_strain) break;
    } else if (strain >= next_row || strain >= spec.final_axial_strain) {
      row_due = true;  // the next step measures, with contact statistics
    }
    const long done = s.step - shear_start;
    if (done > max_shear_steps) return "shearing did not reach the final axial strain";
    if (progress && done % 2000 == 0) {
      const double el = since(t_phase);
      const double rate = done / std::max(el, 1e-9);
      const CurveRow& last = res.curve.back();
      progress({.phase = "shearing", .step = s.step, .steps_per_s = rate,
                .seconds_left = std::max(0.0, static_cast<double>(expected_steps - done)) / std::max(rate, 1e-9),
                .axial_strain = strain, .q_pa = last.q_pa});
    }
  }
  res.shear_steps = s.step - shear_start;
  res.shear_neighbor_builds = s.neighbors.builds - builds_start;
  res.shear_wall_seconds = since(t_phase);
  return {};
}

TriaxialResult run_triaxial(const TriaxialSpec& spec, uint64_t seed, const ProgressFn& progress, int threads_per_run,
                            const ShearObserver& observer) {
  const auto t_start = Clock::now();
  TriaxialResult res;
  res.particles = static_cast<size_t>(spec.particles);
  auto fail = [&](const std::string& why) {
    res.outcome = Outcome::failed(explain_failure(why, spec));
    res.curve.clear();
    res.wall_seconds = since(t_start);
    return res;
  };

  if (const std::string why = relative_density_refusal(spec); !why.empty()) {
    res.outcome = Outcome::bad_input(why);
    return res;
  }
  Model model;
  State s;
  try {
    s = prepare_sample(spec, seed, model);
  } catch (const SampleError& e) {
    res.outcome = Outcome::bad_input(e.what());
    res.wall_seconds = since(t_start);
    return res;
  }
  model.threads = std::max(1, threads_per_run);
  res.dt_s = model.dt_s;
  double mean_d = 0;
  for (double r : s.radius_m) mean_d += 2.0 * r;
  mean_d /= static_cast<double>(s.size());
  res.inertial_number = spec.strain_rate_per_s * mean_d * std::sqrt(spec.density_kg_m3 / spec.confining_pa);
  if (res.inertial_number > 1e-3) {
    std::ostringstream w;
    w << "inertial number " << res.inertial_number << " > 1e-3: shearing may not be quasi-static";
    res.warnings.push_back(w.str());
  }

  // ---- isotropic compression ----
  if (std::string bad = compress_isotropically(spec, model, s, progress); !bad.empty()) return fail(bad);
  res.compression_steps = s.step;
  res.e0 = void_ratio(s);
  if (spec.height_ratio != 1.0) {
    // The walls close a tall cell unevenly: a fast servo compacts it dynamically and lengthens it
    // (2.2 from 2 at the default 1 m/s, in YADE too); a slow one can shorten it (1.88 at 0.1 m/s
    // on Ngo's grains, docs/validation/engine-against-yade.md).
    const double ratio = s.walls.length(2) / (0.5 * (s.walls.length(0) + s.walls.length(1)));
    if (std::abs(ratio / spec.height_ratio - 1.0) > 0.05) {
      std::ostringstream w;
      w << "the cell compressed to a height ratio of " << ratio << ", not sample.height_ratio " << spec.height_ratio
        << ": the servo's speed changes it (servo.max_wall_speed_m_s, now " << spec.servo.max_wall_speed_m_s
        << "; faster lengthens the cell), or set sample.height_ratio to compensate";
      res.warnings.push_back(w.str());
    }
  }

  // ---- fouling: fines into the skeleton's voids, then relaxation to sigma3 ----
  if (spec.fouling.enabled()) {
    FoulingResult fines;
    try {
      fines = insert_fines(spec, seed, model, s);
    } catch (const SampleError& e) {
      res.outcome = Outcome::bad_input(e.what());
      res.curve.clear();
      res.wall_seconds = since(t_start);
      return res;
    }
    res.fines = fines.fines;
    res.vci = fines.vci;
    res.dt_s = model.dt_s;
    const double fines_inertial = spec.strain_rate_per_s * fines.fine_mean_diameter_m *
                                  std::sqrt(spec.fouling.density_kg_m3 * spec.fouling.density_scale / spec.confining_pa);
    res.inertial_number = std::max(res.inertial_number, fines_inertial);
    if (fines_inertial > 1e-3) {
      std::ostringstream w;
      w << "the fines' inertial number " << fines_inertial << " > 1e-3 (fouling.density_scale " << spec.fouling.density_scale
        << "): shearing may not be quasi-static";
      res.warnings.push_back(w.str());
    }
    if (std::string bad = relax_fouled_sample(spec, model, s, fines, progress); !bad.empty()) return fail(bad);
    res.compression_steps = s.step;  // every step before shearing
  }

  // ---- shearing ----
  if (std::string bad = shear_triaxially(spec, model, s, res, progress, observer); !bad.empty()) return fail(bad);
  res.wall_seconds = since(t_start);
  return res;
}

}  // namespace demcal
