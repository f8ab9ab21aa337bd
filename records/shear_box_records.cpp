#include "shear_box_records.hpp"

#include <algorithm>
#include <stdexcept>

namespace demcal {

ShearColumns shear_columns(const std::vector<ShearRow>& curve) {
  ShearColumns out;
  for (const ShearColumnInfo& c : kShearColumnInfo) {
    std::vector<double> values;
    for (const ShearRow& r : curve) values.push_back(r.*c.member);
    out.emplace_back(c.name, std::move(values));
  }
  return out;
}

std::vector<ShearRow> shear_rows(const ShearColumns& columns) {
  std::vector<ShearRow> rows;
  bool first = true;
  for (const ShearColumnInfo& c : kShearColumnInfo) {
    const auto it = std::find_if(columns.begin(), columns.end(), [&](const auto& col) { return col.first == c.name; });
    if (it == columns.end()) throw std::runtime_error(std::string("shear-box run file: no column '") + c.name + "'");
    if (first) rows.resize(it->second.size()), first = false;
    if (it->second.size() != rows.size()) throw std::runtime_error(std::string("shear-box run file: column '") + c.name + "' has another length");
    for (size_t k = 0; k < rows.size(); ++k) rows[k].*c.member = it->second[k];
  }
  return rows;
}

}  // namespace demcal
