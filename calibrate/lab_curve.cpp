#include "lab_curve.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cstdlib>

#include "numeric_csv.hpp"

namespace demcal {

namespace {
LabCurve read_shear_curve(const std::string& path, double normal_stress_pa) {
  const NumericCsv t = read_numeric_csv(path, {"shear_displacement_m", "shear_stress_pa"}, {"vertical_displacement_m"}, "lab curve",
                                        "a direct shear target names the columns shear_displacement_m and shear_stress_pa "
                                        "(optionally vertical_displacement_m)");
  LabCurve c;
  c.path = path;
  c.shear_box = true;
  c.confining_pa = normal_stress_pa;
  const int col_dz = t.index("vertical_displacement_m");
  for (size_t k = 0; k < t.rows.size(); ++k) {
    const std::string where = path + ":" + std::to_string(t.line_numbers[k]);
    const double x = t.rows[k][0];
    if (!c.axial_strain.empty() && !(x > c.axial_strain.back()))
      throw SpecError(where + ": shear_displacement_m must increase from row to row (" + fmt::format("{:g}", x) + " after " +
                      fmt::format("{:g}", c.axial_strain.back()) + ")");
    if (x < 0) throw SpecError(where + ": shear_displacement_m must be >= 0, got " + fmt::format("{:g}", x));
    c.axial_strain.push_back(x);
    c.q_pa.push_back(t.rows[k][1]);
    if (col_dz >= 0) c.volumetric_strain.push_back(t.rows[k][static_cast<size_t>(col_dz)]);
  }
  if (c.axial_strain.size() < 2) throw SpecError(path + ": the lab curve needs at least 2 data rows");
  return c;
}
}  // namespace

LabCurve read_lab_curve(const std::string& path, double confining_pa) {
  if (!(confining_pa > 0)) throw SpecError(path + ": the confining (or normal) stress must be > 0 Pa");
  const std::vector<std::string> header = read_csv_header(path, "lab curve");
  if (std::find(header.begin(), header.end(), "shear_displacement_m") != header.end()) return read_shear_curve(path, confining_pa);
  const NumericCsv t = read_numeric_csv(path, {"axial_strain", "q_pa"}, {"volumetric_strain", "broken_bond_fraction"}, "lab curve",
                                        "the header must name the columns axial_strain and q_pa (optionally volumetric_strain, broken_bond_fraction)");
  LabCurve c;
  c.path = path;
  c.confining_pa = confining_pa;
  const int col_ev = t.index("volumetric_strain"), col_bb = t.index("broken_bond_fraction");
  for (size_t k = 0; k < t.rows.size(); ++k) {
    const std::string where = path + ":" + std::to_string(t.line_numbers[k]);
    const double eps = t.rows[k][0];
    if (!c.axial_strain.empty() && !(eps > c.axial_strain.back()))
      throw SpecError(where + ": axial_strain must increase from row to row (" + fmt::format("{:g}", eps) + " after " +
                      fmt::format("{:g}", c.axial_strain.back()) + ")");
    if (eps < 0 || eps >= 1) throw SpecError(where + ": axial_strain is a fraction in [0, 1), got " + fmt::format("{:g}", eps));
    c.axial_strain.push_back(eps);
    c.q_pa.push_back(t.rows[k][1]);
    if (col_ev >= 0) c.volumetric_strain.push_back(t.rows[k][static_cast<size_t>(col_ev)]);
    if (col_bb >= 0) {
      const double b = t.rows[k][static_cast<size_t>(col_bb)];
      if (!(b >= 0 && b <= 1)) throw SpecError(where + ": broken_bond_fraction is a fraction in [0, 1], got " + fmt::format("{:g}", b));
      c.broken_bond_fraction.push_back(b);
    }
  }
  if (c.axial_strain.size() < 2) throw SpecError(path + ": the lab curve needs at least 2 data rows");
  return c;
}

void set_target_state(LabCurve& c, const std::string& state, const std::string& where) {
  const auto eq = state.find('=');
  const std::string name = state.substr(0, eq);
  const std::string usage = where + ": expected e0=VOID_RATIO or relative_density=FRACTION, got \"" + state + "\"";
  if (eq == std::string::npos || (name != "e0" && name != "relative_density")) throw SpecError(usage);
  char* end = nullptr;
  const std::string text = state.substr(eq + 1);
  const double v = std::strtod(text.c_str(), &end);
  if (text.empty() || *end != '\0') throw SpecError(usage);
  if (name == "e0") {
    if (!(v > 0 && v < 5)) throw SpecError(where + ": e0 is a void ratio in (0, 5), got " + text);
    c.void_ratio = v;
  } else {
    if (!(v >= 0 && v <= 1)) throw SpecError(where + ": relative_density is a fraction in [0, 1], got " + text);
    c.relative_density = v;
  }
  if (c.shear_box) throw SpecError(where + ": a direct shear target's own state is not supported (triaxial targets only)");
}

LabCurve read_lab_target(const std::string& s) {
  // FILE@CONFINING_PA[@STATE]: the state is the last part when it names one.
  std::string head = s, state;
  if (const auto at = s.rfind('@'); at != std::string::npos && s.find('=', at) != std::string::npos) {
    head = s.substr(0, at);
    state = s.substr(at + 1);
  }
  const auto at = head.rfind('@');
  if (at == std::string::npos || at == 0 || at + 1 == head.size())
    throw SpecError("--target " + s + ": expected FILE@CONFINING_PA[@e0=E or @relative_density=DR], e.g. lab_50kpa.csv@50e3@e0=0.62");
  char* end = nullptr;
  const std::string p = head.substr(at + 1);
  const double pa = std::strtod(p.c_str(), &end);
  if (*end != '\0' || !(pa > 0)) throw SpecError("--target " + s + ": the confining stress after '@' must be a number > 0 (Pa)");
  LabCurve c = read_lab_curve(head.substr(0, at), pa);
  if (!state.empty()) set_target_state(c, state, "--target " + s);
  return c;
}

}  // namespace demcal
