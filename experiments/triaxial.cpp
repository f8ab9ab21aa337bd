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

}  // namespace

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
  Model prepared;
  State s;
  try {
    s = prepare_sample(spec, seed, prepared);
  } catch (const SampleError& e) {
    res.outcome = Outcome::bad_input(e.what());
    res.wall_seconds = since(t_start);
    return res;
  }
  prepared.threads = std::max(1, threads_per_run);
  res.spheres = s.size();
  const Model skeleton = std::move(prepared);  // fixed from here on; a fouled sample gets its own
  res.dt_s = skeleton.dt_s;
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
  if (std::string bad = compress_isotropically(spec, skeleton, s, progress); !bad.empty()) return fail(bad);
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
  FoulingResult fines;
  if (spec.fouling.enabled()) {
    try {
      fines = insert_fines(spec, seed, skeleton, s);
    } catch (const SampleError& e) {
      res.outcome = Outcome::bad_input(e.what());
      res.curve.clear();
      res.wall_seconds = since(t_start);
      return res;
    }
    res.fines = fines.fines;
    res.spheres = s.size();
    res.vci = fines.vci;
    res.dt_s = fines.model.dt_s;
    const double fines_inertial = spec.strain_rate_per_s * fines.fine_mean_diameter_m *
                                  std::sqrt(spec.fouling.density_kg_m3 * spec.fouling.density_scale / spec.confining_pa);
    res.inertial_number = std::max(res.inertial_number, fines_inertial);
    if (fines_inertial > 1e-3) {
      std::ostringstream w;
      w << "the fines' inertial number " << fines_inertial << " > 1e-3 (fouling.density_scale " << spec.fouling.density_scale
        << "): shearing may not be quasi-static";
      res.warnings.push_back(w.str());
    }
    if (std::string bad = relax_fouled_sample(spec, fines.model, s, fines, progress); !bad.empty()) return fail(bad);
    res.compression_steps = s.step;  // every step before shearing
  }

  // ---- shearing ----
  const Model& model = spec.fouling.enabled() ? fines.model : skeleton;
  if (std::string bad = shear_triaxially(spec, model, s, res, progress, observer); !bad.empty()) return fail(bad);
  res.wall_seconds = since(t_start);
  return res;
}

}  // namespace demcal
