#include "clump_template.hpp"

#include <cmath>
#include <filesystem>

#include "numeric_csv.hpp"

namespace demcal {

ClumpTemplate read_clump_template(const std::string& path) {
  const NumericCsv t = read_numeric_csv(path, {"x_m", "y_m", "z_m", "radius_m"}, {"asperity"}, "clump template",
                                        "the header must name the columns x_m, y_m, z_m and radius_m (and optionally asperity)");
  const int asperity_column = t.index("asperity");
  ClumpTemplate c;
  c.name = std::filesystem::path(path).stem().string();
  for (size_t k = 0; k < t.rows.size(); ++k) {
    if (!(t.rows[k][3] > 0))
      throw SpecError(path + ":" + std::to_string(t.line_numbers[k]) + ": column 'radius_m': expected a radius > 0");
    c.centre_m.push_back({t.rows[k][0], t.rows[k][1], t.rows[k][2]});
    c.radius_m.push_back(t.rows[k][3]);
    if (asperity_column >= 0) {
      const double flag = t.rows[k][static_cast<size_t>(asperity_column)];
      if (flag != 0.0 && flag != 1.0)
        throw SpecError(path + ":" + std::to_string(t.line_numbers[k]) +
                        ": column 'asperity': expected 0 (a sphere of the rigid clump) or 1 (a bonded asperity)");
      c.asperity_host.push_back(flag == 1.0 ? 0 : -1);  // the host is found below
    }
  }
  if (c.radius_m.empty()) throw SpecError(path + ": the clump template has no spheres");
  if (asperity_column < 0) return c;
  if (asperity_count(c) == c.radius_m.size()) throw SpecError(path + ": every sphere is an asperity; the clump needs a core");
  // Each asperity is bonded to the core sphere it touches. Touching, not overlapping, keeps the
  // grain's volume the core's union plus the asperities' and lets the contact act in compression only.
  for (size_t a = 0; a < c.radius_m.size(); ++a) {
    if (c.asperity_host[a] < 0) continue;
    double best_gap = INFINITY;
    int host = -1;
    for (size_t h = 0; h < c.radius_m.size(); ++h) {
      if (c.asperity_host[h] >= 0) continue;  // asperities (this one included) host nothing
      const double gap = norm(c.centre_m[a] - c.centre_m[h]) - c.radius_m[a] - c.radius_m[h];
      if (std::abs(gap) < std::abs(best_gap)) best_gap = gap, host = static_cast<int>(h);
    }
    const double tolerance = 1e-3 * c.radius_m[a];
    if (!(std::abs(best_gap) <= tolerance))
      throw SpecError(path + ":" + std::to_string(t.line_numbers[a]) + ": the asperity must touch a core sphere (nearest gap " +
                      std::to_string(best_gap) + " m, expected within " + std::to_string(tolerance) + " m of zero)");
    c.asperity_host[a] = host;
  }
  for (size_t a = 0; a < c.radius_m.size(); ++a)
    for (size_t b = 0; b < c.radius_m.size(); ++b)
      if (b != a && is_asperity(c, a) && norm(c.centre_m[a] - c.centre_m[b]) < c.radius_m[a] + c.radius_m[b] - 1e-3 * c.radius_m[a] &&
          static_cast<size_t>(c.asperity_host[a]) != b)
        throw SpecError(path + ":" + std::to_string(t.line_numbers[a]) + ": the asperity overlaps sphere at line " +
                        std::to_string(t.line_numbers[b]) + " (asperities may only touch their host)");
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
