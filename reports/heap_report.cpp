#include "heap_report.hpp"

#include <nlohmann/json.hpp>

#include <fmt/format.h>

#include <cmath>

#include "plotting.hpp"
#include "run_files.hpp"
#include "vec3.hpp"

namespace demcal {

void write_heap_outputs(const std::string& dir, const HeapResult& r, const std::string& command, bool plot) {
  std::string profile = "ring_radius_m,top_m,in_fit\n";
  for (const HeapProfilePoint& p : r.profile) profile += fmt::format("{:.9g},{:.9g},{}\n", p.radius_m, p.top_m, p.in_fit ? 1 : 0);
  write_text_atomically(dir + "/profile.csv", profile);
  std::string spheres = "x_m,y_m,z_m,radius_m\n";
  for (size_t i = 0; i < r.sphere_position_m.size(); ++i)
    spheres += fmt::format("{:.9g},{:.9g},{:.9g},{:.9g}\n", r.sphere_position_m[i].x, r.sphere_position_m[i].y,
                           r.sphere_position_m[i].z, r.sphere_radius_m[i]);
  write_text_atomically(dir + "/spheres.csv", spheres);

  // The fitted flank as a line through the fit rings' mean point with the fitted slope.
  double sx = 0, sy = 0, k = 0;
  for (const HeapProfilePoint& p : r.profile)
    if (p.in_fit) sx += p.radius_m, sy += p.top_m, ++k;
  const double slope = -std::tan(r.angle_deg * kPi / 180.0);
  const double x0 = k ? sx / k : 0, y0 = k ? sy / k : 0;
  nlohmann::ordered_json j;
  j["status"] = r.outcome.text();
  j["angle_of_repose_deg"] = r.angle_deg;
  j["angle_standard_error_deg"] = r.angle_se_deg;
  j["cone_angle_deg"] = r.cone_angle_deg;
  j["height_m"] = r.height_m;
  j["toe_radius_m"] = r.toe_radius_m;
  j["grains"] = r.grains;
  j["carpet_spheres"] = r.carpet_spheres;
  j["broken_bonds"] = r.broken_bonds;
  j["touched_walls"] = r.touched_walls;
  j["settle_steps"] = r.settle_steps;
  j["release_steps"] = r.release_steps;
  j["dt_s"] = r.dt_s;
  j["wall_seconds"] = r.wall_seconds;
  j["method"] = "flank: rings of half a mean diameter about the column's axis, highest grain top per ring, "
                "least-squares line (GSL) over the rings between 20 % and 80 % of the heap's height; angle = atan(-slope)";
  j["command"] = command;
  write_text_atomically(dir + "/heap.json", j.dump(2) + "\n");
  if (!plot || !r.ok()) return;
  write_text_atomically(
      dir + "/heap.gp",
      fmt::format("# Reproduce the data with: {}\n{}set output 'heap.svg'\nset datafile separator ','\n"
                  "set xlabel 'distance from the heap axis (m)'\nset ylabel 'height above the carpet (m)'\nset size ratio -1\n"
                  "set key top right\nset title 'angle of repose {:.1f} +- {:.1f} deg (flank fit), cone {:.1f} deg'\n"
                  "f(x) = {:.9g} + ({:.9g}) * (x - {:.9g})\n"
                  "plot 'spheres.csv' every ::1 using (sqrt(($1-{:.9g})**2+($2-{:.9g})**2)):($3-{:.9g}) with points pt 7 ps 0.2 lc rgb '#b0b0b0' title 'grain spheres', \\\n"
                  "     'profile.csv' every ::1 using 1:2 with linespoints pt 7 ps 0.5 lc rgb '#1f77b4' title 'surface (highest top per ring)', \\\n"
                  "     [{:.9g}:{:.9g}] f(x) with lines lw 2 lc rgb '#d62728' title 'flank fit'\n",
                  command, gnuplot_preamble(), r.angle_deg, r.angle_se_deg, r.cone_angle_deg, y0, slope, x0, r.axis_x_m,
                  r.axis_y_m, r.floor_m, 0.0, r.toe_radius_m));
  run_gnuplot(dir, "heap.gp");
}

}  // namespace demcal
