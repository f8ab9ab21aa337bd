#include "clump_template.hpp"

#include <filesystem>

#include "numeric_csv.hpp"

namespace demcal {

ClumpTemplate read_clump_template(const std::string& path) {
  const NumericCsv t = read_numeric_csv(path, {"x_m", "y_m", "z_m", "radius_m"}, {}, "clump template",
                                        "the header must name the columns x_m, y_m, z_m and radius_m");
  ClumpTemplate c;
  c.name = std::filesystem::path(path).stem().string();
  for (size_t k = 0; k < t.rows.size(); ++k) {
    if (!(t.rows[k][3] > 0))
      throw SpecError(path + ":" + std::to_string(t.line_numbers[k]) + ": column 'radius_m': expected a radius > 0");
    c.centre_m.push_back({t.rows[k][0], t.rows[k][1], t.rows[k][2]});
    c.radius_m.push_back(t.rows[k][3]);
  }
  if (c.radius_m.empty()) throw SpecError(path + ": the clump template has no spheres");
  return c;
}

ClumpTemplate find_clump_template(const std::string& name_or_path, const std::string& shapes_dir) {
  if (std::filesystem::is_regular_file(name_or_path)) return read_clump_template(name_or_path);
  const std::string shipped = (std::filesystem::path(shapes_dir) / (name_or_path + ".csv")).string();
  if (std::filesystem::is_regular_file(shipped)) return read_clump_template(shipped);
  std::string known;
  std::error_code ec;
  for (const auto& e : std::filesystem::directory_iterator(shapes_dir, ec))
    if (e.path().extension() == ".csv") known += (known.empty() ? "" : ", ") + e.path().stem().string();
  throw SpecError(name_or_path + ": no such clump template file, and no shipped template of that name (shipped: " +
                  (known.empty() ? "none" : known) + ")");
}

}  // namespace demcal
