#include "run_outputs.hpp"


#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <stdexcept>

namespace demcal {

RunScalars run_scalars(const TriaxialResult& result, const CurveMetrics& m) {
  RunScalars s;
  if (!result.ok()) {
    s.fit_status = "not fitted";
    return s;
  }
  s.e0 = result.e0, s.q_peak_pa = m.q_peak_pa, s.axial_strain_at_peak = m.axial_strain_at_peak;
  s.phi_peak_deg = m.phi_peak_deg, s.E50_pa = m.E50_pa;
  s.E0_pa = m.fit.E0_pa, s.q_ult_pa = m.fit.q_ult_pa, s.fit_rmse_pa = m.fit.rmse_pa;
  s.fit_status = m.fit.ok ? "ok" : "failed: " + m.fit.message;
  if (result.fines > 0) s.vci = result.vci, s.fines = static_cast<double>(result.fines);
  return s;
}

std::string summary_json(const TriaxialResult& r, const CurveMetrics& m, uint64_t seed) {
  const long steps = r.compression_steps + r.shear_steps;
  // Particle-steps count every sphere a step moves: with fines, the skeleton's and theirs (the fines
  // only from insertion on, but counted for every step, so a fouled run's rate reads low).
  const double spheres = static_cast<double>(r.particles + r.fines);
  const double rate = r.wall_seconds > 0 ? spheres * steps / r.wall_seconds : NAN;
  const double shear_rate = r.shear_wall_seconds > 0 ? spheres * r.shear_steps / r.shear_wall_seconds : NAN;
  // A clump is one particle of many spheres: the engine's work goes with the spheres (0: an
  // external engine that did not say).
  const double shear_sphere_rate =
      r.shear_wall_seconds > 0 && r.spheres > 0 ? static_cast<double>(r.spheres) * r.shear_steps / r.shear_wall_seconds : NAN;
  const RunScalars scalars = run_scalars(r, m);
  nlohmann::ordered_json j;  // NaN and infinities are written as null
  j["particles"] = r.particles;
  j["spheres"] = r.spheres;
  j["seed"] = seed;
  for (const RunScalarField& f : kRunScalarFields) j[f.name] = scalars.*f.member;
  j["fit_status"] = scalars.fit_status;
  j["steps"] = steps;
  j["compression_steps"] = r.compression_steps;
  j["shear_steps"] = r.shear_steps;
  j["shear_neighbor_builds"] = r.shear_neighbor_builds;
  j["dt_s"] = r.dt_s;
  j["wall_seconds"] = r.wall_seconds;
  j["particle_steps_per_s"] = rate;
  j["shear_particle_steps_per_s"] = shear_rate;
  j["shear_sphere_steps_per_s"] = shear_sphere_rate;
  j["inertial_number"] = r.inertial_number;
  j["warnings"] = r.warnings;
  j["status"] = r.outcome.text();
  return j.dump(2) + "\n";
}

std::string describe_run_outputs() {
  std::string s = "# run scalars: summary.json, runs.csv, run.h5 /scalars, the runs table (study: summarised by replicate, cov-study)\n";
  for (const RunScalarField& f : kRunScalarFields)
    s += fmt::format("{}  {}  {}{}\n", f.name, f.unit, f.study ? "study  " : "", f.meaning);
  s += "fit_status  text  \"ok\", \"failed: <reason>\" or \"not fitted\"\n# curve columns: curve.csv, run.h5 /curve\n";
  for (const CurveColumnInfo& c : kCurveColumnInfo) s += fmt::format("{}  {}  {}\n", c.name, c.unit, c.meaning);
  s += "# shear-box curve columns: shear_curve.csv, run.h5 /shear_box\n";
  for (const ShearColumnInfo& c : kShearColumnInfo) s += fmt::format("{}  {}  {}\n", c.name, c.unit, c.meaning);
  s += "# shear-box metrics: its summary.json (null for a failed run)\n";
  for (const ShearMetricInfo& c : kShearMetricInfo) s += fmt::format("{}  {}  {}\n", c.name, c.unit, c.meaning);
  return s;
}

std::string shear_summary_json(const ShearBoxResult& r, const ShearBoxOptions& o, uint64_t seed, const std::string& command) {
  const ShearBoxMetrics m = r.ok() ? shear_box_metrics(r.curve, o.normal_stress_pa) : ShearBoxMetrics{};
  const long steps = r.consolidation_steps + r.shear_steps;
  nlohmann::ordered_json j;  // NaN is written as null
  const bool ok = r.ok();
  auto number = [&](double v) { return ok ? v : NAN; };
  j["protocol"] = "shear_box";
  j["grains"] = r.grains;
  j["spheres"] = r.spheres;
  j["seed"] = seed;
  j["length_m"] = o.length_m;
  j["width_m"] = o.width_m;
  j["normal_stress_pa"] = o.normal_stress_pa;
  j["height_m"] = number(r.height_m);
  j["split_height_m"] = number(r.split_height_m);
  j["e0"] = number(r.e0);
  for (const ShearMetricInfo& f : kShearMetricInfo) j[f.name] = number(m.*f.member);
  j["steps"] = steps;
  j["consolidation_steps"] = r.consolidation_steps;
  j["shear_steps"] = r.shear_steps;
  j["dt_s"] = r.dt_s;
  j["wall_seconds"] = r.wall_seconds;
  j["particle_steps_per_s"] = r.wall_seconds > 0 ? static_cast<double>(r.spheres) * steps / r.wall_seconds : NAN;
  j["inertial_number"] = r.inertial_number;
  j["warnings"] = r.warnings;
  j["method"] = "stresses per row are means over its steps; tau = force on the lower half's sides / (L W) (the drive of the upper half adds the damping's drag on the grains it carries); residual = mean of "
                "the rows in the last 20 % of the displacement; phi = atan(tau / sigma_n); dilation angle = steepest "
                "least-squares slope of vertical on horizontal displacement over 5 rows";
  j["command"] = command;
  j["status"] = r.outcome.text();
  return j.dump(2) + "\n";
}

}  // namespace demcal
