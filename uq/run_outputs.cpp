#include "run_outputs.hpp"

#include "temporary_path.hpp"

#include <fmt/format.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <stdexcept>

namespace demcal {

namespace {
std::string number(double x) { return std::isfinite(x) ? fmt::format("{:.17g}", x) : "null"; }
std::string quoted(const std::string& s) {
  std::string out = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') out += '\\';
    if (c == '\n') { out += "\\n"; continue; }
    out += c;
  }
  return out + "\"";
}
}  // namespace

void write_text_atomically(const std::string& path, const std::string& text) {
  const std::string tmp = unique_temporary_path(path);
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw std::runtime_error(path + ": cannot write " + tmp);
    out << text;
    out.close();
    if (!out) {
      std::remove(tmp.c_str());
      throw std::runtime_error(path + ": write failed (disk full?)");
    }
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    std::remove(tmp.c_str());
    throw std::runtime_error(path + ": cannot rename " + tmp);
  }
}

void write_curve_csv(const std::string& path, const std::vector<CurveRow>& curve) {
  std::string text;
  for (int c = 0; c < kCurveColumnCount; ++c) text += std::string(c ? "," : "") + kCurveColumns[c];
  text += "\n";
  for (const CurveRow& r : curve) {
    for (int c = 0; c < kCurveColumnCount; ++c) text += fmt::format("{}{:.17g}", c ? "," : "", curve_value(r, c));
    text += "\n";
  }
  write_text_atomically(path, text);
}

std::string summary_json(const TriaxialResult& r, const CurveMetrics& m, uint64_t seed) {
  const long steps = r.compression_steps + r.shear_steps;
  const double rate = r.wall_seconds > 0 ? static_cast<double>(r.particles) * steps / r.wall_seconds : NAN;
  const double shear_rate =
      r.shear_wall_seconds > 0 ? static_cast<double>(r.particles) * r.shear_steps / r.shear_wall_seconds : NAN;
  std::string warnings = "[";
  for (size_t i = 0; i < r.warnings.size(); ++i) warnings += (i ? ", " : "") + quoted(r.warnings[i]);
  warnings += "]";
  const bool have = r.ok();
  return fmt::format(
      "{{\n"
      "  \"particles\": {},\n  \"seed\": {},\n  \"e0\": {},\n  \"q_peak_pa\": {},\n"
      "  \"axial_strain_at_peak\": {},\n  \"phi_peak_deg\": {},\n  \"E0_pa\": {},\n  \"q_ult_pa\": {},\n"
      "  \"E50_pa\": {},\n  \"fit_rmse_pa\": {},\n  \"fit_status\": {},\n  \"steps\": {},\n"
      "  \"compression_steps\": {},\n  \"shear_steps\": {},\n  \"shear_neighbor_builds\": {},\n  \"dt_s\": {},\n  \"wall_seconds\": {},\n"
      "  \"particle_steps_per_s\": {},\n  \"shear_particle_steps_per_s\": {},\n  \"inertial_number\": {},\n  \"warnings\": {},\n  \"status\": {}\n}}\n",
      r.particles, seed, have ? number(r.e0) : "null", number(m.q_peak_pa), number(m.axial_strain_at_peak),
      number(m.phi_peak_deg), number(m.fit.E0_pa), number(m.fit.q_ult_pa), number(m.E50_pa), number(m.fit.rmse_pa),
      quoted(!have ? "not fitted" : (m.fit.ok ? "ok" : "failed: " + m.fit.message)), steps, r.compression_steps,
      r.shear_steps, r.shear_neighbor_builds, number(r.dt_s), number(r.wall_seconds), number(rate), number(shear_rate), number(r.inertial_number), warnings,
      quoted(r.status));
}

}  // namespace demcal
