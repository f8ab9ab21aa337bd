#include "lab_curve.hpp"

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <sstream>

namespace demcal {

namespace {
std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> cells;
  std::string cell;
  std::istringstream s(line);
  while (std::getline(s, cell, ',')) {
    const auto b = cell.find_first_not_of(" \t\r"), e = cell.find_last_not_of(" \t\r");
    cells.push_back(b == std::string::npos ? "" : cell.substr(b, e - b + 1));
  }
  if (!line.empty() && line.back() == ',') cells.push_back("");
  return cells;
}

bool blank(const std::string& line) { return line.find_first_not_of(" \t\r") == std::string::npos; }
}  // namespace

LabCurve read_lab_curve(const std::string& path, double confining_pa) {
  std::ifstream in(path);
  if (!in) throw SpecError(path + ": cannot open the lab curve (missing or unreadable)");
  if (!(confining_pa > 0)) throw SpecError(path + ": the confining stress must be > 0 Pa");
  LabCurve c;
  c.path = path;
  c.confining_pa = confining_pa;
  std::string line;
  int line_no = 0;
  std::vector<std::string> header;
  int col_eps = -1, col_q = -1, col_ev = -1;
  while (std::getline(in, line)) {
    ++line_no;
    if (blank(line) || line[line.find_first_not_of(" \t")] == '#') continue;
    const auto cells = split(line);
    const std::string where = path + ":" + std::to_string(line_no);
    if (header.empty()) {
      header = cells;
      for (int i = 0; i < static_cast<int>(cells.size()); ++i) {
        if (cells[i] == "axial_strain") col_eps = i;
        if (cells[i] == "q_pa") col_q = i;
        if (cells[i] == "volumetric_strain") col_ev = i;
      }
      if (col_eps < 0 || col_q < 0)
        throw SpecError(where + ": the header must name the columns axial_strain and q_pa (optionally volumetric_strain); got '" +
                        line + "'");
      continue;
    }
    if (cells.size() != header.size())
      throw SpecError(where + ": expected " + std::to_string(header.size()) + " cells as in the header, got " +
                      std::to_string(cells.size()));
    auto number = [&](int col) {
      const std::string& text = cells[col];
      char* end = nullptr;
      errno = 0;
      const double v = std::strtod(text.c_str(), &end);
      if (text.empty() || *end != '\0' || errno == ERANGE || !std::isfinite(v))
        throw SpecError(where + ": column '" + header[col] + "': expected a number, got '" + text + "'");
      return v;
    };
    const double eps = number(col_eps);
    if (!c.axial_strain.empty() && !(eps > c.axial_strain.back()))
      throw SpecError(where + ": axial_strain must increase from row to row (" + cells[col_eps] + " after " +
                      std::to_string(c.axial_strain.back()) + ")");
    if (eps < 0 || eps >= 1) throw SpecError(where + ": axial_strain is a fraction in [0, 1), got " + cells[col_eps]);
    c.axial_strain.push_back(eps);
    c.q_pa.push_back(number(col_q));
    if (col_ev >= 0) c.volumetric_strain.push_back(number(col_ev));
  }
  if (header.empty()) throw SpecError(path + ": the lab curve is empty (expected a header and data rows)");
  if (c.axial_strain.size() < 2) throw SpecError(path + ": the lab curve needs at least 2 data rows");
  return c;
}

LabCurve read_lab_target(const std::string& s) {
  const auto at = s.rfind('@');
  if (at == std::string::npos || at == 0 || at + 1 == s.size())
    throw SpecError("--target " + s + ": expected FILE@CONFINING_PA, e.g. lab_50kpa.csv@50e3");
  char* end = nullptr;
  const std::string p = s.substr(at + 1);
  const double pa = std::strtod(p.c_str(), &end);
  if (*end != '\0' || !(pa > 0)) throw SpecError("--target " + s + ": the confining stress after '@' must be a number > 0 (Pa)");
  return read_lab_curve(s.substr(0, at), pa);
}

}  // namespace demcal
