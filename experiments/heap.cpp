#include "heap.hpp"

#include "option_table.hpp"
#include "vec3.hpp"

#include <gsl/gsl_fit.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <sstream>

namespace demcal {

namespace {


constexpr double inf = INFINITY;

const OptionKey<HeapOptions> kHeapKeys[] = {
    {{"heap", "column_aspect_ratio", KeyKind::number, "2.0", 0.25, 10, true, false, "height / width of the settled column"}, &HeapOptions::column_aspect_ratio},
    {{"heap", "release_speed_m_s", KeyKind::number, "0.05", 0, inf, true, false, "outward speed of the released walls, m/s"}, &HeapOptions::release_speed_m_s},
    {{"heap", "gravity_m_s2", KeyKind::number, "9.81", 0, inf, true, false, "gravitational acceleration, m/s2"}, &HeapOptions::gravity_m_s2},
    {{"heap", "column_solid_fraction", KeyKind::number, "0.2", 0.01, 0.5, true, false, "solid fraction of the loose column the grains are inserted into"}, &HeapOptions::column_solid_fraction},
    {{"heap", "carpet_diameter_factor", KeyKind::number, "0.5", 0.05, 2, true, false, "floor carpet sphere diameter / mean grain diameter"}, &HeapOptions::carpet_diameter_factor},
    {{"heap", "rest_kinetic_ratio", KeyKind::number, "1e-6", 0, 1, true, false, "at rest: kinetic energy per grain below ratio * m g d"}, &HeapOptions::rest_kinetic_ratio},
    {{"heap", "max_time_s", KeyKind::number, "20.0", 0, inf, true, false, "simulated time allowed for each of settling and release, s"}, &HeapOptions::max_time_s},
};

using Clock = std::chrono::steady_clock;


// Kinetic energy at rest: below ratio * sum over grains of m g d.
double rest_energy_j(const State& s, size_t grain_spheres, double g, double d, double ratio) {
  double mass = 0;
  for (size_t k = 0; k < s.clumps.size(); ++k) mass += 1.0 / s.clumps.inv_mass[k];
  for (size_t i = 0; i < grain_spheres; ++i)
    if (s.clump_of.empty() || s.clump_of[i] < 0) mass += 1.0 / s.inv_mass[i];
  return ratio * mass * g * d;
}

}  // namespace

HeapOptions default_heap_options() { return load_option_table<HeapOptions>("", kHeapKeys); }

std::string describe_heap_keys() { return describe_option_table<HeapOptions>(kHeapKeys); }

HeapOptions load_heap_options(const std::string& spec_path, const std::vector<Override>& overrides) {
  return load_option_table<HeapOptions>(spec_path, kHeapKeys, overrides);
}

void measure_heap(const std::vector<Vec3>& pos, const std::vector<double>& rad, double axis_x, double axis_y,
                  double floor_m, double ring_m, HeapResult& r) {
  std::vector<double> top;
  for (size_t i = 0; i < pos.size(); ++i) {
    const double rho = std::hypot(pos[i].x - axis_x, pos[i].y - axis_y);
    const size_t ring = static_cast<size_t>(rho / ring_m);
    if (ring >= top.size()) top.resize(ring + 1, -INFINITY);
    top[ring] = std::max(top[ring], pos[i].z + rad[i] - floor_m);
  }
  r.height_m = 0;
  for (double t : top) r.height_m = std::max(r.height_m, t);
  // The toe: the last ring, going out from the axis without a gap, that holds a grain.
  size_t toe = 0;
  while (toe + 1 < top.size() && std::isfinite(top[toe + 1])) ++toe;
  r.toe_radius_m = (static_cast<double>(toe) + 1.0) * ring_m;
  r.cone_angle_deg = std::atan(r.height_m / r.toe_radius_m) * 180.0 / kPi;
  std::vector<double> x, y;
  r.profile.clear();
  for (size_t k = 0; k <= toe && k < top.size(); ++k) {
    const bool flank = top[k] >= 0.2 * r.height_m && top[k] <= 0.8 * r.height_m;
    r.profile.push_back({(static_cast<double>(k) + 0.5) * ring_m, top[k], flank});
    if (flank) x.push_back((static_cast<double>(k) + 0.5) * ring_m), y.push_back(top[k]);
  }
  if (x.size() < 3) {
    r.outcome = Outcome::failed("the heap has no flank to fit (fewer than 3 rings between 20 % and 80 % of its height)");
    return;
  }
  double c0, c1, cov00, cov01, cov11, sumsq;
  gsl_fit_linear(x.data(), 1, y.data(), 1, x.size(), &c0, &c1, &cov00, &cov01, &cov11, &sumsq);
  // gsl_fit_linear estimates the covariance from the scatter about the line (s^2 = sumsq / (n - 2)).
  const double se = std::sqrt(cov11);
  r.angle_deg = std::atan(-c1) * 180.0 / kPi;
  r.angle_se_deg = se / (1.0 + c1 * c1) * 180.0 / kPi;
}

HeapResult run_heap(const TriaxialSpec& spec, const HeapOptions& opt, uint64_t seed, const ProgressFn& progress,
                    int threads_per_run) {
  const auto t_start = Clock::now();
  HeapResult res;
  auto fail = [&](const std::string& why) {
    res.outcome = Outcome::failed(why);
    res.wall_seconds = std::chrono::duration<double>(Clock::now() - t_start).count();
    return res;
  };
  if (spec.simulator.enabled()) {
    res.outcome = Outcome::bad_input(spec.source + ": [simulator] runs the triaxial test on another engine; the heap runs on demcal's");
    return res;
  }

  // The column: grains inserted at random (no overlaps, clumps by their own spheres) into a box of
  // square footprint W, filled to column_solid_fraction; it settles to about 0.58 solid, so W is
  // chosen for a settled height of aspect_ratio W.
  const size_t n = static_cast<size_t>(spec.particles);
  Rng size_rng(seed, RngStream::sizes);
  const std::vector<double> radii = sample_radii(spec.sizes, n, size_rng);
  double mean_d = 0, solid = 0;
  for (double r : radii) mean_d += 2.0 * r / static_cast<double>(n), solid += 4.0 / 3.0 * kPi * r * r * r;
  const double width = std::cbrt(solid / (0.58 * opt.column_aspect_ratio));
  const double loose_height = opt.column_aspect_ratio * width * 0.58 / opt.column_solid_fraction;
  const double carpet_d = opt.carpet_diameter_factor * mean_d;
  // Room for a heap as flat as 20 degrees at a bulk solid fraction of 0.58.
  const double r20 = std::cbrt(3.0 * solid / 0.58 / (kPi * std::tan(20.0 * kPi / 180.0)));
  const double half_domain = std::max(1.3 * r20, width);
  const double centre = half_domain, floor_top = carpet_d;
  Model model;
  State s;
  try {
    s = grains_in_box(spec, radii, {width, width, loose_height}, {centre - 0.5 * width, centre - 0.5 * width, floor_top}, seed,
                      model, "the column", "lower heap.column_solid_fraction");
  } catch (const SampleError& e) {
    res.outcome = Outcome::bad_input(e.what());
    return res;
  }
  model.gravity_m_s2 = {0, 0, -opt.gravity_m_s2};
  model.threads = std::max(1, threads_per_run);
  const size_t grain_spheres = s.size();
  res.grains = n;

  // The carpet: a square grid of touching fixed spheres over the whole floor.
  const int per_side = static_cast<int>(std::ceil(2.0 * half_domain / carpet_d));
  for (int a = 0; a < per_side; ++a)
    for (int b = 0; b < per_side; ++b) {
      s.add_sphere(0.5 * carpet_d, 0.0, 0.0, {(a + 0.5) * carpet_d, (b + 0.5) * carpet_d, 0.5 * carpet_d});  // fixed
    }
  s.wall_free.assign(s.size(), 0);
  for (size_t i = grain_spheres; i < s.size(); ++i) s.wall_free[i] = 1;
  res.carpet_spheres = s.size() - grain_spheres;
  // Walls: the column's four sides, the floor under the carpet, a lid far above.
  Walls& w = s.walls;
  w.position_m = {centre - 0.5 * width, centre + 0.5 * width, centre - 0.5 * width, centre + 0.5 * width, 0.0,
                  floor_top + loose_height + width};
  for (int k = 0; k < 6; ++k) w.mode[k] = WallMode::fixed, w.inward_speed_m_s[k] = 0.0;
  s.friction_tan = std::tan(spec.friction_deg * kPi / 180.0);
  s.rolling_friction = spec.rolling_friction;
  s.neighbors = NeighborList{};
  build_neighbors(model, s);
  res.dt_s = model.dt_s;

  const double rest = rest_energy_j(s, grain_spheres, opt.gravity_m_s2, mean_d, opt.rest_kinetic_ratio);
  const long max_steps = static_cast<long>(opt.max_time_s / model.dt_s);
  const long interval = spec.check_interval_steps;
  auto run_until_rest = [&](const char* phase, bool releasing, long& steps) -> std::string {
    const long start = s.step;
    const auto t_phase = Clock::now();
    for (;;) {
      step(model, s, false);
      if (releasing)
        for (int k = 0; k < 4; ++k) {
          const bool out = (k % 2 == 0) ? w.position_m[k] <= 0.0 : w.position_m[k] >= 2.0 * half_domain;
          if (w.mode[k] == WallMode::velocity && out) w.mode[k] = WallMode::fixed, w.inward_speed_m_s[k] = 0.0;
        }
      if ((s.step - start) % interval != 0) continue;
      const std::string bad = check_state(s);
      if (!bad.empty()) {
        std::ostringstream m;
        m << bad << " during " << phase << ". Likely cause: a time step too long for the contacts or bonds, or walls "
          << "withdrawn too fast. Keys: numerics.timestep_factor (now " << spec.timestep_factor
          << "; try half), heap.release_speed_m_s (now " << opt.release_speed_m_s << ")";
        return m.str();
      }
      bool walls_moving = false;
      for (int k = 0; k < 4; ++k) walls_moving = walls_moving || w.mode[k] != WallMode::fixed;
      // Rotation is left out: a grain spinning about its contact normal meets no resistance in the
      // linear law (nothing slides at the contact point), keeps its spin for ever, and changes
      // nothing in the heap.
      const double ke = translational_kinetic_energy_j(s);
      if (!std::isfinite(ke)) return std::string("non-finite kinetic energy during ") + phase;
      if (!walls_moving && ke < rest && s.step - start > interval) {
        steps = s.step - start;
        return {};
      }
      if (s.step - start > max_steps) {
        std::ostringstream m;
        m << "the grains did not come to rest in " << opt.max_time_s << " s of " << phase << " (kinetic energy " << ke
          << " J, rest below " << rest << " J). Likely cause: too little simulated time, or a rest criterion below the "
          << "grains' residual jitter. Keys: heap.max_time_s (now " << opt.max_time_s << "), heap.rest_kinetic_ratio (now "
          << opt.rest_kinetic_ratio << "), material.damping (now " << spec.damping << ")";
        return m.str();
      }
      if (progress && (s.step - start) % (interval * 10) == 0) {
        const double el = std::chrono::duration<double>(Clock::now() - t_phase).count();
        progress({.phase = phase, .step = s.step, .steps_per_s = (s.step - start) / std::max(el, 1e-9), .kinetic_energy_ratio = ke / rest});
      }
    }
  };

  if (std::string bad = run_until_rest("settling", false, res.settle_steps); !bad.empty()) return fail(bad);
  for (int k = 0; k < 4; ++k) w.mode[k] = WallMode::velocity, w.prescribed_speed_m_s[k] = -opt.release_speed_m_s;
  if (std::string bad = run_until_rest("release", true, res.release_steps); !bad.empty()) return fail(bad);

  res.broken_bonds = s.bonds.broken;
  res.sphere_position_m.assign(s.position_m.begin(), s.position_m.begin() + static_cast<long>(grain_spheres));
  res.sphere_radius_m.assign(s.radius_m.begin(), s.radius_m.begin() + static_cast<long>(grain_spheres));
  for (size_t i = 0; i < grain_spheres; ++i)
    for (int a = 0; a < 2; ++a)
      if (s.position_m[i][a] - s.radius_m[i] < w.position_m[2 * a] + mean_d ||
          s.position_m[i][a] + s.radius_m[i] > w.position_m[2 * a + 1] - mean_d)
        res.touched_walls = true;
  res.axis_x_m = res.axis_y_m = centre;
  res.floor_m = floor_top;
  measure_heap(res.sphere_position_m, res.sphere_radius_m, centre, centre, floor_top, 0.5 * mean_d, res);
  res.wall_seconds = std::chrono::duration<double>(Clock::now() - t_start).count();
  return res;
}

}  // namespace demcal
