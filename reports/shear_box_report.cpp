#include "shear_box_report.hpp"

#include <nlohmann/json.hpp>

#include <fmt/format.h>

#include <filesystem>
#include <stdexcept>

#include "plotting.hpp"
#include "run_outputs.hpp"

namespace demcal {

ShearColumns shear_columns(const std::vector<ShearRow>& curve) {
  ShearColumns out;
  for (int c = 0; c < kShearColumnCount; ++c) {
    std::vector<double> values;
    for (const ShearRow& r : curve) values.push_back(r.*kShearMembers[c]);
    out.emplace_back(kShearColumns[c], std::move(values));
  }
  return out;
}

std::vector<ShearRow> shear_rows(const ShearColumns& columns) {
  std::vector<ShearRow> rows;
  for (int c = 0; c < kShearColumnCount; ++c) {
    const auto it = std::find_if(columns.begin(), columns.end(), [&](const auto& col) { return col.first == kShearColumns[c]; });
    if (it == columns.end()) throw std::runtime_error(std::string("shear-box run file: no column '") + kShearColumns[c] + "'");
    if (c == 0) rows.resize(it->second.size());
    if (it->second.size() != rows.size()) throw std::runtime_error(std::string("shear-box run file: column '") + kShearColumns[c] + "' has another length");
    for (size_t k = 0; k < rows.size(); ++k) rows[k].*kShearMembers[c] = it->second[k];
  }
  return rows;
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
  j["tau_peak_pa"] = number(m.tau_peak_pa);
  j["shear_strain_at_peak"] = number(m.shear_strain_at_peak);
  j["phi_peak_deg"] = number(m.phi_peak_deg);
  j["tau_residual_pa"] = number(m.tau_residual_pa);
  j["phi_residual_deg"] = number(m.phi_residual_deg);
  j["max_dilation_m"] = number(m.max_dilation_m);
  j["final_vertical_displacement_m"] = number(m.final_vertical_displacement_m);
  j["dilation_angle_deg"] = number(m.dilation_angle_deg);
  j["normal_stress_max_deviation"] = number(m.normal_stress_max_deviation);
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

void write_shear_box_outputs(const std::string& dir, const std::vector<ShearRow>& curve, const std::string& summary,
                             const ShearBoxOptions& o, const std::string& command, bool plot) {
  std::error_code ec;
  for (const char* f : {"shear_curve.csv", "shear.gp", "shear.svg"}) std::filesystem::remove(dir + "/" + f, ec);
  if (!curve.empty()) {
    std::string csv;
    for (int c = 0; c < kShearColumnCount; ++c) csv += std::string(c ? "," : "") + kShearColumns[c];
    csv += "\n";
    for (const ShearRow& r : curve) {
      for (int c = 0; c < kShearColumnCount; ++c) csv += fmt::format("{}{:.17g}", c ? "," : "", r.*kShearMembers[c]);
      csv += "\n";
    }
    write_text_atomically(dir + "/shear_curve.csv", csv);
  }
  write_text_atomically(dir + "/summary.json", summary);
  if (!plot || curve.empty()) return;
  const ShearBoxMetrics m = shear_box_metrics(curve, o.normal_stress_pa);
  write_text_atomically(
      dir + "/shear.gp",
      fmt::format("# Reproduce the data with: {}\n{}set terminal svg size 760,760 dynamic font 'sans,13' background rgb 'white'\n"
                  "set output 'shear.svg'\nset datafile separator ','\n"
                  "set multiplot layout 2,1 title 'normal stress {:.4g} kPa: peak {:.4g} kPa ({:.1f} deg), residual {:.4g} kPa ({:.1f} deg)'\n"
                  "set xlabel 'shear displacement (mm)'\nset ylabel 'shear stress (kPa)'\nset key bottom right\n"
                  "plot 'shear_curve.csv' every ::1 using ($1*1e3):($3/1e3) with lines lw 2 lc rgb '#1f77b4' title 'across the shear plane (lower half)', \\\n"
                  "     '' every ::1 using ($1*1e3):($5/1e3) with lines lc rgb '#b0b0b0' title 'drive of the upper half'\n"
                  "set ylabel 'vertical displacement (mm)'\nset key top left\n"
                  "plot 'shear_curve.csv' every ::1 using ($1*1e3):($7*1e3) with lines lw 2 lc rgb '#d62728' title 'top plate (dilation +)'\n"
                  "unset multiplot\n",
                  command, gnuplot_preamble(), o.normal_stress_pa / 1e3, m.tau_peak_pa / 1e3, m.phi_peak_deg,
                  m.tau_residual_pa / 1e3, m.phi_residual_deg));
  run_gnuplot(dir, "shear.gp");
}

}  // namespace demcal
