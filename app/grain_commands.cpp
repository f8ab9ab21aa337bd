// demcal shape and make-grain: clump templates and generated grains.
#include "commands.hpp"

#include <fmt/format.h>
#include <nlohmann/json.hpp>
#include <cstdio>
#include <filesystem>

#include "clump_template.hpp"
#include "grain_generator.hpp"
#include "run_outputs.hpp"
#include "spec.hpp"

namespace fs = std::filesystem;

namespace demcal::cli {

// demcal shape: a clump template's union mass properties and 2-D shape indices as JSON on stdout.
// Mass properties are the rigid core's (asperities are bodies of their own); the 2-D indices are
// the whole grain's silhouette, asperities included.
int shape_command(const std::string& name, int orientations) {
  if (orientations < 2) throw SpecError("--orientations: expected at least 2");
  const ClumpTemplate t = find_clump_template(name, DEMCAL_SHAPES_DIR);
  const ClumpMassProperties m = union_mass_properties(t);
  const ProjectionIndices p = projection_indices(t, orientations);
  auto vec = [](Vec3 v) { return nlohmann::ordered_json{v.x, v.y, v.z}; };
  nlohmann::ordered_json j;
  j["template"] = t.name;
  j["spheres"] = t.radius_m.size();
  j["asperities"] = asperity_count(t);
  j["asperity_volume_m3"] = asperity_volume_m3(t);
  j["union_volume_m3"] = m.volume_m3;
  j["union_volume_error_m3"] = m.volume_error_m3;
  j["sum_of_sphere_volumes_m3"] = m.sum_of_spheres_m3;
  j["centroid_m"] = vec(m.centroid_m);
  j["principal_inertia_per_density_m5"] = {m.principal_inertia_m5[0], m.principal_inertia_m5[1], m.principal_inertia_m5[2]};
  j["principal_inertia_errors_m5"] = {m.inertia_error_m5[0], m.inertia_error_m5[1], m.inertia_error_m5[2]};
  j["principal_axes"] = {vec(m.principal_axes[0]), vec(m.principal_axes[1]), vec(m.principal_axes[2])};
  j["circularity"] = p.circularity_mean;
  j["circularity_sd"] = p.circularity_sd;
  j["axis_ratio"] = p.axis_ratio_mean;
  j["axis_ratio_sd"] = p.axis_ratio_sd;
  j["orientations"] = p.orientations;
  j["method"] = fmt::format(
      "union of spheres on {} randomly shifted voxel grids of {:.4g} m (errors: standard errors over the shifts); "
      "circularity 4 pi A / P^2 and axis ratio b/a of the equal-moment ellipse of the silhouette, mean and sd over random orientations",
      m.shifts, m.cell_m);
  std::printf("%s\n", j.dump(2).c_str());
  return 0;
}

namespace {

// demcal make-grain: an angular multi-sphere grain (engine/grain_generator.hpp) written as a clump
// template CSV, with its shape against the targets as JSON on stdout.

}  // namespace

int make_grain_command(const GrainRequest& g) {
  if (!(g.length_m > 0)) throw SpecError("--length-m: expected a length > 0");
  if (!(g.elongation > 0 && g.elongation <= 1)) throw SpecError("--elongation: expected I/L in (0, 1]");
  if (!(g.flatness > 0 && g.flatness <= 1)) throw SpecError("--flatness: expected S/I in (0, 1]");
  if (g.faces < 0 || g.faces > 200) throw SpecError("--faces: expected 0 to 200 random faces");
  if (g.spheres < 1 || g.spheres > 200) throw SpecError("--spheres: expected 1 to 200");
  if (!(g.min_radius_fraction >= 0 && g.min_radius_fraction < 1)) throw SpecError("--min-radius-fraction: expected [0, 1)");
  const ConvexPolyhedron poly = ballast_polyhedron(g.length_m, g.elongation, g.flatness, g.faces, g.seed);
  FilledGrain fill = fill_polyhedron(poly, g.spheres, g.min_radius_fraction);
  const ClumpMassProperties m = union_mass_properties(fill.grain);
  const GrainDimensions d = clump_dimensions(fill.grain, m);
  const ProjectionIndices p = projection_indices(fill.grain, 200);
  const double rmin = *std::min_element(fill.grain.radius_m.begin(), fill.grain.radius_m.end());
  const double rmax = *std::max_element(fill.grain.radius_m.begin(), fill.grain.radius_m.end());
  const std::string command = fmt::format("demcal make-grain {} --length-m {} --elongation {} --flatness {} --faces {} --spheres {} "
                                          "--min-radius-fraction {} --seed {}",
                                          g.out, g.length_m, g.elongation, g.flatness, g.faces, g.spheres, g.min_radius_fraction, g.seed);
  std::ostringstream csv;
  csv.precision(17);
  csv << "# An angular multi-sphere grain (engine/grain_generator.hpp), made by:\n# " << command << "\n"
      << fmt::format("# {} spheres fill {:.3f} of a {}-face polyhedron L {:.4g} m, EI {:.3f}, FI {:.3f}; the clump: EI {:.3f}, FI {:.3f}\n",
                     fill.grain.radius_m.size(), fill.covered_fraction, 6 + g.faces, g.length_m, g.elongation, g.flatness,
                     d.elongation(), d.flatness())
      << "x_m,y_m,z_m,radius_m\n";
  for (size_t k = 0; k < fill.grain.radius_m.size(); ++k)
    csv << fill.grain.centre_m[k].x << "," << fill.grain.centre_m[k].y << "," << fill.grain.centre_m[k].z << "," << fill.grain.radius_m[k] << "\n";
  const fs::path parent = fs::path(g.out).parent_path();
  std::error_code ec;
  if (!parent.empty()) fs::create_directories(parent, ec);
  write_text_atomically(g.out, csv.str());
  nlohmann::ordered_json j;
  j["template"] = g.out;
  j["command"] = command;
  j["spheres"] = fill.grain.radius_m.size();
  j["radius_min_m"] = rmin;
  j["radius_max_m"] = rmax;
  j["polyhedron"] = {{"faces", 6 + g.faces}, {"long_m", g.length_m}, {"elongation", g.elongation}, {"flatness", g.flatness},
                     {"volume_m3", fill.polyhedron_volume_m3}};
  j["clump"] = {{"long_m", d.long_m}, {"intermediate_m", d.intermediate_m}, {"short_m", d.short_m}, {"elongation", d.elongation()},
                {"flatness", d.flatness()}, {"union_volume_m3", m.volume_m3}, {"covered_fraction", fill.covered_fraction},
                {"circularity_2d", p.circularity_mean}, {"axis_ratio_2d", p.axis_ratio_mean}};
  std::printf("%s\n", j.dump(2).c_str());
  return 0;
}

}  // namespace demcal::cli
