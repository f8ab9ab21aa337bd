#include "shear_box.hpp"

#include "option_table.hpp"
#include "vec3.hpp"

#include <gsl/gsl_fit.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <sstream>

namespace demcal {

namespace {

double tan_deg(double deg) { return std::tan(deg * kPi / 180.0); }
double atan_deg(double x) { return std::atan(x) * 180.0 / kPi; }

constexpr double inf = INFINITY;

const OptionKey<ShearBoxOptions> kShearBoxKeys[] = {
    {{"shear_box", "length_m", KeyKind::number, "0.06", 0, inf, true, false, "box length along the shear, m"}, &ShearBoxOptions::length_m},
    {{"shear_box", "width_m", KeyKind::number, "0.06", 0, inf, true, false, "box width, m"}, &ShearBoxOptions::width_m},
    {{"shear_box", "normal_stress_pa", KeyKind::number, "25e3", 0, inf, true, false, "normal stress held by the top plate, Pa"}, &ShearBoxOptions::normal_stress_pa},
    {{"shear_box", "shear_speed_m_s", KeyKind::number, "0.01", 0, inf, true, false, "speed of the upper half, m/s"}, &ShearBoxOptions::shear_speed_m_s},
    {{"shear_box", "final_shear_strain", KeyKind::number, "0.10", 0, 0.5, true, false, "shear displacement / box length at which shearing stops"}, &ShearBoxOptions::final_shear_strain},
    {{"shear_box", "curve_shear_strain_step", KeyKind::number, "0.0025", 0, 0.1, true, false, "shear strain between curve rows"}, &ShearBoxOptions::curve_shear_strain_step},
    {{"shear_box", "gravity_m_s2", KeyKind::number, "0", 0, inf, false, false, "gravity along -z, m/s2 (0: none, as the triaxial cell)"}, &ShearBoxOptions::gravity_m_s2},
};

using Clock = std::chrono::steady_clock;
double since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

// The four side blocks of a box of length L and width W whose halves meet at split_m, the upper
// half displaced by d along x. Each is L thick (more than any displacement, final_shear_strain <=
// 0.5) and reaches far beyond the sample in y and z, so that its only edges a grain can meet are
// those at the split.
void place_side_blocks(Walls& w, double length, double width, double split_m, double reach_m, double d) {
  const double lo_y = -width, hi_y = 2.0 * width;
  w.blocks.resize(4);
  w.blocks[lower_back].lo_m = {-length, lo_y, -reach_m};
  w.blocks[lower_back].hi_m = {0.0, hi_y, split_m};
  w.blocks[lower_front].lo_m = {length, lo_y, -reach_m};
  w.blocks[lower_front].hi_m = {2.0 * length, hi_y, split_m};
  w.blocks[upper_back].lo_m = {d - length, lo_y, split_m};
  w.blocks[upper_back].hi_m = {d, hi_y, reach_m};
  w.blocks[upper_front].lo_m = {length + d, lo_y, split_m};
  w.blocks[upper_front].hi_m = {2.0 * length + d, hi_y, reach_m};
}

// Least-squares slope of y on x over rows [first, first + count).
double window_slope(const std::vector<ShearRow>& c, size_t first, size_t count) {
  std::vector<double> x(count), y(count);
  for (size_t k = 0; k < count; ++k) x[k] = c[first + k].shear_displacement_m, y[k] = c[first + k].vertical_displacement_m;
  double c0, c1, cov00, cov01, cov11, sumsq;
  gsl_fit_linear(x.data(), 1, y.data(), 1, count, &c0, &c1, &cov00, &cov01, &cov11, &sumsq);
  return c1;
}

std::string explain_failure(const std::string& what, const TriaxialSpec& spec, const ShearBoxOptions& o) {
  std::ostringstream m;
  m.precision(3);
  m << what << ". ";
  if (what.find("did not converge") != std::string::npos) {
    m << "Likely cause: the top plate cannot bring this sample to rest within the step budget. Keys: "
         "triaxial.max_compression_steps (now "
      << spec.max_compression_steps << ", 0 = automatic), triaxial.stability_criterion (now " << spec.stability_criterion
      << "), triaxial.stress_tolerance (now " << spec.stress_tolerance << "), servo.max_wall_speed_m_s (now "
      << spec.servo.max_wall_speed_m_s << ")";
  } else {
    m << "Likely cause: a time step too long for the contacts, or the box sheared faster than the grains can follow. "
         "Keys: numerics.timestep_factor (now "
      << spec.timestep_factor << "; try half), shear_box.shear_speed_m_s (now " << o.shear_speed_m_s << ")";
  }
  return m.str();
}

}  // namespace

ShearBoxOptions default_shear_box_options() { return load_option_table<ShearBoxOptions>("", kShearBoxKeys); }

std::string describe_shear_box_keys() { return describe_option_table<ShearBoxOptions>(kShearBoxKeys); }

ShearBoxOptions load_shear_box_options(const std::string& spec_path, const std::vector<Override>& overrides) {
  return load_option_table<ShearBoxOptions>(spec_path, kShearBoxKeys, overrides);
}

std::string shear_box_canonical_toml(const ShearBoxOptions& o) {
  std::ostringstream out;
  out.precision(17);
  out << "\n[shear_box]\n";
  for (const OptionKey<ShearBoxOptions>& k : kShearBoxKeys) out << k.schema.key << " = " << o.*k.number << "\n";
  return out.str();
}

ShearBoxMetrics shear_box_metrics(const std::vector<ShearRow>& c, double target) {
  ShearBoxMetrics m;
  if (c.empty()) return m;
  size_t peak = 0;
  for (size_t k = 0; k < c.size(); ++k) {
    if (c[k].shear_stress_pa > c[peak].shear_stress_pa) peak = k;
    m.max_dilation_m = std::max(m.max_dilation_m, c[k].vertical_displacement_m);
    if (k > 0) m.normal_stress_max_deviation = std::max(m.normal_stress_max_deviation, std::abs(c[k].normal_stress_pa - target) / target);
  }
  m.tau_peak_pa = c[peak].shear_stress_pa;
  m.shear_strain_at_peak = c[peak].shear_strain;
  m.phi_peak_deg = atan_deg(c[peak].shear_stress_pa / c[peak].normal_stress_pa);
  const double from = 0.8 * c.back().shear_displacement_m;
  double tau = 0, sigma = 0;
  int rows = 0;
  for (const ShearRow& r : c)
    if (r.shear_displacement_m >= from) tau += r.shear_stress_pa, sigma += r.normal_stress_pa, ++rows;
  m.tau_residual_pa = tau / rows;
  m.phi_residual_deg = atan_deg(tau / sigma);
  m.final_vertical_displacement_m = c.back().vertical_displacement_m;
  constexpr size_t kWindow = 5;
  double steepest = -INFINITY;
  for (size_t k = 0; k + kWindow <= c.size(); ++k) steepest = std::max(steepest, window_slope(c, k, kWindow));
  m.dilation_angle_deg = std::isfinite(steepest) ? atan_deg(steepest) : 0.0;
  return m;
}

ShearBoxResult run_shear_box(const TriaxialSpec& spec, const ShearBoxOptions& o, uint64_t seed, const ProgressFn& progress,
                             int threads_per_run, const ShearBoxObserver& observer) {
  const auto t_start = Clock::now();
  ShearBoxResult res;
  auto fail = [&](const std::string& why) {
    res.outcome = Outcome::failed(explain_failure(why, spec, o));
    res.curve.clear();
    res.wall_seconds = since(t_start);
    return res;
  };
  if (spec.simulator.enabled()) {
    res.outcome = Outcome::bad_input(spec.source + ": [simulator] runs the triaxial test on another engine; the shear box runs on demcal's");
    return res;
  }
  if (const std::string why = relative_density_refusal(spec); !why.empty()) {
    res.outcome = Outcome::bad_input(why);
    return res;
  }
  if (spec.rolling == RollingConvention::yade_mindlin && spec.rolling_stiffness_nm_per_rad > 0) {
    // That convention turns a moment at every wall's contact, and the box's split sides are blocks.
    res.outcome = Outcome::bad_input(spec.source + ": key 'material.rolling_convention': \"yade_mindlin\" turns rolling moments "
                                     "at the walls, which the shear box's blocks do not carry; use rolling_convention = "
                                     "\"relative\" (particle pairs only) in the shear box");
    return res;
  }

  // ---- the loose column: grains at random, no overlaps, in the box's footprint ----
  const size_t n = static_cast<size_t>(spec.particles);
  Rng size_rng(seed, RngStream::sizes);
  const std::vector<double> radii = sample_radii(spec.sizes, n, size_rng);
  double solid = 0, max_d = 0, mean_d = 0;
  for (double r : radii) solid += 4.0 / 3.0 * kPi * r * r * r, max_d = std::max(max_d, 2.0 * r), mean_d += 2.0 * r / n;
  const double length = o.length_m, width = o.width_m;
  if (std::min(length, width) < 2.0 * max_d) {
    std::ostringstream m;
    m << spec.source << ": the shear box (shear_box.length_m " << length << ", width_m " << width
      << " m) is narrower than two of its largest grains (" << max_d << " m): enlarge the box or make the grains smaller "
      << "(sample.diameter_m); ASTM D3080 asks for a box at least ten grains wide";
    res.outcome = Outcome::bad_input(m.str());
    return res;
  }
  if (std::min(length, width) < 10.0 * max_d) {
    std::ostringstream w;
    w << "the box is " << std::min(length, width) / max_d << " largest grains wide, fewer than ASTM D3080's 10";
    res.warnings.push_back(w.str());
  }
  const double loose_height = solid / (length * width * spec.initial_solid_fraction);
  Model model;
  State s;
  try {
    s = grains_in_box(spec, radii, {length, width, loose_height}, {}, seed, model, "the shear box sample",
                      "lower sample.initial_solid_fraction");
  } catch (const SampleError& e) {
    res.outcome = Outcome::bad_input(e.what());
    return res;
  }
  model.gravity_m_s2 = {0, 0, -o.gravity_m_s2};
  model.threads = std::max(1, threads_per_run);
  res.grains = n;
  res.spheres = s.size();
  res.dt_s = model.dt_s;
  res.inertial_number = 0.1 * o.shear_speed_m_s * std::sqrt(spec.density_kg_m3 / o.normal_stress_pa);
  if (res.inertial_number > 1e-3) {
    std::ostringstream w;
    w << "inertial number " << res.inertial_number << " > 1e-3: shearing may not be quasi-static (lower shear_box.shear_speed_m_s)";
    res.warnings.push_back(w.str());
  }

  // ---- walls: planes for the floor, top plate and y sides; the x sides are blocks ----
  Walls& w = s.walls;
  const double reach = 10.0 * loose_height + length;
  // The x planes stand behind the blocks, out of every grain's reach; they only set the servo's
  // speed cap (walls.cpp), v_max = 3 H / (3 L + W + H) servo.max_wall_speed_m_s.
  w.position_m = {-length, 2.0 * length, 0.0, width, 0.0, loose_height};
  for (int k = 0; k < 6; ++k) w.mode[k] = WallMode::fixed, w.inward_speed_m_s[k] = 0.0;
  w.mode[5] = WallMode::stress_servo;
  w.target_stress_pa[5] = o.normal_stress_pa;
  w.loaded_area_m2[5] = w.loaded_area_m2[4] = length * width;
  place_side_blocks(w, length, width, 0.5 * loose_height, reach, 0.0);
  s.neighbors = NeighborList{};
  build_neighbors(model, s);

  // ---- consolidation ----
  s.friction_tan = tan_deg(spec.compaction_friction_deg);
  s.rolling_friction = spec.compaction_rolling_friction;
  long max_steps = spec.max_compression_steps;
  if (max_steps == 0) {
    const double closing_steps = loose_height / std::max(spec.servo.max_wall_speed_m_s, 1e-12) / model.dt_s;
    max_steps = static_cast<long>(std::min(2e8, 20.0 * closing_steps + 2e6));
  }
  const long interval = spec.check_interval_steps;
  const auto t_consolidation = Clock::now();
  for (;;) {
    const bool check = (s.step + 1) % interval == 0;
    step(model, s, check);
    if (!check) continue;
    if (const std::string bad = check_state(s); !bad.empty()) return fail(bad + " during consolidation");
    const double unbalanced = unbalanced_force_ratio(s);
    const double sigma = w.stress_pa(5);
    if (std::abs(sigma - o.normal_stress_pa) <= spec.stress_tolerance * o.normal_stress_pa && unbalanced < spec.stability_criterion)
      break;
    if (s.step >= max_steps) {
      std::ostringstream m;
      m << "consolidation did not converge in " << max_steps << " steps (unbalanced " << unbalanced << ", top plate " << sigma
        << " Pa)";
      return fail(m.str());
    }
    if (progress && s.step % (interval * 10) == 0)
      progress({.phase = "consolidation", .step = s.step, .steps_per_s = s.step / std::max(since(t_consolidation), 1e-9),
                .unbalanced = unbalanced, .normal_stress_pa = sigma});
  }
  res.consolidation_steps = s.step;
  const double h0 = w.position_m[5] - w.position_m[4];
  res.height_m = h0;
  res.e0 = (length * width * h0 - s.solid_volume_m3) / s.solid_volume_m3;
  res.split_height_m = 0.5 * h0;
  place_side_blocks(w, length, width, res.split_height_m, reach, 0.0);  // at zero displacement only the seam moves

  // ---- shearing ----
  s.friction_tan = tan_deg(spec.friction_deg);  // existing springs are capped at the next step
  s.rolling_friction = spec.rolling_friction;
  w.blocks[upper_back].velocity_m_s = w.blocks[upper_front].velocity_m_s = {o.shear_speed_m_s, 0.0, 0.0};
  const double area = length * width;
  const double final_displacement = o.final_shear_strain * length;
  const long expected_steps = static_cast<long>(final_displacement / o.shear_speed_m_s / model.dt_s);
  const long max_shear_steps = 2 * expected_steps + 100000;
  const long shear_start = s.step;
  const double x0 = w.blocks[upper_back].hi_m.x;
  const auto t_phase = Clock::now();

  // Sums over the steps of the current row.
  double drive = 0, reaction = 0, normal = 0;
  long steps_in_row = 0;
  auto add_step = [&]() {
    drive -= w.blocks[upper_back].force_n.x + w.blocks[upper_front].force_n.x;
    reaction += w.blocks[lower_back].force_n.x + w.blocks[lower_front].force_n.x;
    normal += w.stress_pa(5);
    ++steps_in_row;
  };
  auto emit_row = [&](double d) {
    ShearRow r;
    r.shear_displacement_m = d;
    r.shear_strain = d / length;
    r.shear_stress_pa = reaction / steps_in_row / area;
    r.shear_stress_corrected_pa = reaction / steps_in_row / (width * (length - d));
    r.drive_shear_stress_pa = drive / steps_in_row / area;
    r.normal_stress_pa = normal / steps_in_row;
    r.vertical_displacement_m = (w.position_m[5] - w.position_m[4]) - h0;
    r.stress_ratio = r.shear_stress_pa / r.normal_stress_pa;
    r.phi_mob_deg = atan_deg(r.stress_ratio);
    r.coordination = coordination_number(s);
    r.unbalanced_ratio = unbalanced_force_ratio(s);
    res.curve.push_back(r);
    drive = reaction = normal = 0, steps_in_row = 0;
    if (observer) observer(model, s, r);
  };
  add_step();  // the first row: the consolidated sample, from its last step (a check, with statistics)
  emit_row(0.0);
  double next_row = o.curve_shear_strain_step * length;
  bool row_due = false;
  for (;;) {
    step(model, s, row_due);
    add_step();
    const double d = w.blocks[upper_back].hi_m.x - x0;
    if (row_due) {
      emit_row(d);
      row_due = false;
      while (next_row <= d) next_row += o.curve_shear_strain_step * length;
      if (const std::string bad = check_state(s); !bad.empty()) return fail(bad + " during shearing");
      if (!std::isfinite(res.curve.back().shear_stress_pa)) return fail("non-finite shear stress during shearing");
      if (d >= final_displacement) break;
    } else if (d >= next_row || d >= final_displacement) {
      row_due = true;  // the next step measures, with contact statistics
    }
    const long done = s.step - shear_start;
    if (done > max_shear_steps) return fail("shearing did not reach the final shear strain");
    if (progress && done % 2000 == 0) {
      const double rate = done / std::max(since(t_phase), 1e-9);
      progress({.phase = "shearing", .step = s.step, .steps_per_s = rate,
                .seconds_left = std::max(0.0, static_cast<double>(expected_steps - done)) / std::max(rate, 1e-9),
                .shear_strain = d / length, .shear_stress_pa = res.curve.back().shear_stress_pa});
    }
  }
  res.shear_steps = s.step - shear_start;
  res.wall_seconds = since(t_start);
  return res;
}

}  // namespace demcal
