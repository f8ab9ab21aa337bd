#include "numeric_csv.hpp"

#include <algorithm>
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

std::vector<std::string> read_csv_header(const std::string& path, const std::string& what) {
  std::ifstream in(path);
  if (!in) throw SpecError(path + ": cannot open the " + what + " (missing or unreadable)");
  std::string line;
  while (std::getline(in, line))
    if (!blank(line) && line[line.find_first_not_of(" \t")] != '#') return split(line);
  throw SpecError(path + ": the " + what + " is empty (expected a header and data rows)");
}

int NumericCsv::index(const std::string& column) const {
  const auto it = std::find(columns.begin(), columns.end(), column);
  return it == columns.end() ? -1 : static_cast<int>(it - columns.begin());
}

NumericCsv read_numeric_csv(const std::string& path, const std::vector<std::string>& required,
                            const std::vector<std::string>& optional, const std::string& what,
                            const std::string& header_hint) {
  std::ifstream in(path);
  if (!in) throw SpecError(path + ": cannot open the " + what + " (missing or unreadable)");
  NumericCsv t;
  t.path = path;
  std::vector<std::string> header;
  std::vector<int> cell_of;  // header position of each of t.columns
  std::string line;
  int line_no = 0;
  while (std::getline(in, line)) {
    ++line_no;
    if (blank(line) || line[line.find_first_not_of(" \t")] == '#') continue;
    const auto cells = split(line);
    const std::string where = path + ":" + std::to_string(line_no);
    if (header.empty()) {
      header = cells;
      auto find = [&](const std::string& name) {
        const auto it = std::find(header.begin(), header.end(), name);
        return it == header.end() ? -1 : static_cast<int>(it - header.begin());
      };
      for (const std::string& name : required) {
        if (find(name) < 0) throw SpecError(where + ": " + header_hint + "; got '" + line + "'");
        t.columns.push_back(name), cell_of.push_back(find(name));
      }
      for (const std::string& name : optional)
        if (find(name) >= 0) t.columns.push_back(name), cell_of.push_back(find(name));
      continue;
    }
    if (cells.size() != header.size())
      throw SpecError(where + ": expected " + std::to_string(header.size()) + " cells as in the header, got " +
                      std::to_string(cells.size()));
    std::vector<double> row;
    for (size_t c = 0; c < t.columns.size(); ++c) {
      const std::string& text = cells[static_cast<size_t>(cell_of[c])];
      char* end = nullptr;
      errno = 0;
      const double v = std::strtod(text.c_str(), &end);
      if (text.empty() || *end != '\0' || errno == ERANGE || !std::isfinite(v))
        throw SpecError(where + ": column '" + t.columns[c] + "': expected a number, got '" + text + "'");
      row.push_back(v);
    }
    t.rows.push_back(row);
    t.line_numbers.push_back(line_no);
  }
  if (header.empty()) throw SpecError(path + ": the " + what + " is empty (expected a header and data rows)");
  return t;
}

}  // namespace demcal
