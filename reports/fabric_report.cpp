#include "fabric_report.hpp"

#include <cmath>
#include <filesystem>
#include <sstream>

#include "plotting.hpp"
#include "run_files.hpp"
#include "vec3.hpp"

namespace demcal {

namespace {


double q_over_p(const Tensor3& s) {
  const double p = (s[0][0] + s[1][1] + s[2][2]) / 3.0;
  return p != 0 ? (s[2][2] - 0.5 * (s[0][0] + s[1][1])) / p : NAN;
}

double largest_shear_pa(const Tensor3& s) {
  return std::max({std::abs(s[0][1]), std::abs(s[0][2]), std::abs(s[1][2]), std::abs(s[1][0]), std::abs(s[2][0]), std::abs(s[2][1])});
}

struct Column {
  const char* name;
  double (*value)(const FabricRecord&);
};

// fabric.csv, in order. Stresses compression positive; anisotropies signed (+: major along z).
const Column kColumns[] = {
    {"axial_strain", [](const FabricRecord& r) { return r.row.axial_strain; }},
    {"q_over_p_walls", [](const FabricRecord& r) { return r.row.q_pa / r.row.p_pa; }},
    {"q_over_p_love_weber", [](const FabricRecord& r) { return q_over_p(r.snapshot.love_weber_pa); }},
    {"q_over_p_fabric", [](const FabricRecord& r) { return r.snapshot.all.rb_q_over_p; }},
    {"sigma_xx_love_weber_pa", [](const FabricRecord& r) { return r.snapshot.love_weber_pa[0][0]; }},
    {"sigma_yy_love_weber_pa", [](const FabricRecord& r) { return r.snapshot.love_weber_pa[1][1]; }},
    {"sigma_zz_love_weber_pa", [](const FabricRecord& r) { return r.snapshot.love_weber_pa[2][2]; }},
    {"largest_shear_love_weber_pa", [](const FabricRecord& r) { return largest_shear_pa(r.snapshot.love_weber_pa); }},
    {"sigma_x_walls_pa", [](const FabricRecord& r) { return r.snapshot.wall_stress_pa[0]; }},
    {"sigma_y_walls_pa", [](const FabricRecord& r) { return r.snapshot.wall_stress_pa[1]; }},
    {"sigma_z_walls_pa", [](const FabricRecord& r) { return r.snapshot.wall_stress_pa[2]; }},
    {"contacts", [](const FabricRecord& r) { return static_cast<double>(r.snapshot.all.contacts); }},
    {"contacts_coarse_coarse", [](const FabricRecord& r) { return static_cast<double>(r.snapshot.contacts_by_kind[coarse_coarse]); }},
    {"contacts_coarse_fine", [](const FabricRecord& r) { return static_cast<double>(r.snapshot.contacts_by_kind[coarse_fine]); }},
    {"contacts_fine_fine", [](const FabricRecord& r) { return static_cast<double>(r.snapshot.contacts_by_kind[fine_fine]); }},
    {"mean_fn_coarse_coarse_n", [](const FabricRecord& r) { return r.snapshot.mean_normal_force_by_kind[coarse_coarse]; }},
    {"mean_fn_coarse_fine_n", [](const FabricRecord& r) { return r.snapshot.mean_normal_force_by_kind[coarse_fine]; }},
    {"mean_fn_fine_fine_n", [](const FabricRecord& r) { return r.snapshot.mean_normal_force_by_kind[fine_fine]; }},
    {"mean_fn_n", [](const FabricRecord& r) { return r.snapshot.mean_normal_force_n; }},
    {"max_fn_n", [](const FabricRecord& r) { return r.snapshot.max_normal_force_n; }},
    {"bodies", [](const FabricRecord& r) { return static_cast<double>(r.snapshot.bodies); }},
    {"rattlers", [](const FabricRecord& r) { return static_cast<double>(r.snapshot.rattlers); }},
    {"coordination", [](const FabricRecord& r) { return r.snapshot.coordination; }},
    {"mechanical_coordination", [](const FabricRecord& r) { return r.snapshot.coordination_no_rattlers; }},
    {"a", [](const FabricRecord& r) { return r.snapshot.all.a_scalar; }},
    {"a_n", [](const FabricRecord& r) { return r.snapshot.all.an_scalar; }},
    {"a_t", [](const FabricRecord& r) { return r.snapshot.all.at_scalar; }},
    {"phi1_minus_phi3", [](const FabricRecord& r) { return r.snapshot.all.fabric_spread; }},
    {"major_tilt_deg", [](const FabricRecord& r) { return r.snapshot.all.major_tilt_deg; }},
    {"f0_n", [](const FabricRecord& r) { return r.snapshot.all.f0_n; }},
    {"a_coarse", [](const FabricRecord& r) { return r.snapshot.coarse.a_scalar; }},
    {"a_n_coarse", [](const FabricRecord& r) { return r.snapshot.coarse.an_scalar; }},
    {"a_t_coarse", [](const FabricRecord& r) { return r.snapshot.coarse.at_scalar; }},
    {"ft_over_fn", [](const FabricRecord& r) { return r.snapshot.all.ft_over_fn; }},
};

std::string number(double v) {
  std::ostringstream s;
  s.precision(10);
  s << v;
  return s.str();
}

// A strain for a legend: "3 %", "0.5 %".
std::string percent(double strain) {
  std::ostringstream s;
  s.precision(3);
  s << 100 * strain << " %";
  return s.str();
}

// Contact density per polar band (summed over azimuth), per steradian over 1/(4 pi) per contact:
// 1 everywhere for an isotropic fabric.
std::vector<double> meridian_density(const FabricSnapshot& f, const FabricOptions& o) {
  std::vector<double> out(static_cast<size_t>(o.rose_polar_bins), 0.0);
  const double band_solid_angle = 2.0 * kPi / o.rose_polar_bins;  // of the upper hemisphere's 2 pi
  for (int p = 0; p < o.rose_polar_bins; ++p) {
    long count = 0;
    for (int q = 0; q < o.rose_azimuth_bins; ++q) count += f.rose_count[p * o.rose_azimuth_bins + q];
    out[p] = f.all.contacts ? count / static_cast<double>(f.all.contacts) / band_solid_angle * 2.0 * kPi : 0.0;
  }
  return out;
}

std::string plot_script(const FabricRecorder& rec) {
  const std::vector<FabricRecord>& r = rec.records();
  const FabricOptions& o = rec.options();
  std::ostringstream g;
  g << "# The fabric plots of this run: cd into its folder, then gnuplot fabric.gp\n";
  // Meridian rose: density against the angle from the loading axis, first and last snapshot,
  // mirrored into the four quadrants of a vertical plane.
  for (size_t k : {size_t{0}, r.size() - 1}) {
    const std::vector<double> d = meridian_density(r[k].snapshot, o);
    g << "$rose" << k << " << EOD\n";
    // One closed curve: up to right (theta 0 -> 90 from +z), right to down, down to left, left to up.
    const int n = o.rose_polar_bins;
    auto point = [&](int p, bool lower, bool left) {
      const double theta = std::acos(1.0 - (p + 0.5) / n) * 180.0 / kPi;  // mid-band, from the axis
      const double from_up = lower ? 180.0 - theta : theta;
      g << (left ? 90.0 + from_up : 90.0 - from_up) << " " << d[p] << "\n";  // gnuplot's angle from +x
    };
    for (int p = 0; p < n; ++p) point(p, false, false);
    for (int p = n - 1; p >= 0; --p) point(p, true, false);
    for (int p = 0; p < n; ++p) point(p, true, true);
    for (int p = n - 1; p >= 0; --p) point(p, false, true);
    point(0, false, false);
    g << "EOD\n";
  }
  g << gnuplot_preamble() << "set datafile separator ','\nset key top left\n";
  g << "set output 'anisotropy.svg'\nset xlabel 'axial strain (%)'\nset ylabel 'anisotropy (signed; + along the axis)'\n"
       "plot 'fabric.csv' using (100*column('axial_strain')):(column('a')) with linespoints title 'a (contact normals)', "
       "'' using (100*column('axial_strain')):(column('a_n')) with linespoints title 'a_{n} (normal forces)', "
       "'' using (100*column('axial_strain')):(column('a_t')) with linespoints title 'a_{t} (tangential forces)', "
       "'' using (100*column('axial_strain')):(column('q_over_p_fabric')) with lines dashtype 2 lw 2 "
       "title '(2/5)(a + a_{n} + 3/2 a_{t})', "
       "'' using (100*column('axial_strain')):(column('q_over_p_love_weber')) with points pt 7 title 'q/p (Love-Weber)'\n";
  g << "set output 'rose.svg'\nunset xlabel\nunset ylabel\nset datafile separator whitespace\nset polar\nset angles degrees\n"
       "set size square\nunset xtics\nunset ytics\nset border 0\nset grid polar 30\nset key outside right\n"
       "set title 'contact normals, vertical plane, z up: density / isotropic'\n";
  g << "plot $rose0 using 1:2 with linespoints title 'axial strain " << percent(r.front().row.axial_strain) << "', "
    << "$rose" << r.size() - 1 << " using 1:2 with linespoints title 'axial strain " << percent(r.back().row.axial_strain)
    << "'\n";
  g << "unset polar\nunset title\nset size nosquare\nset border\nset xtics\nset ytics\nset grid\nset key inside top right\n"
       "set datafile separator ','\nset output 'forces.svg'\nset logscale y\nset xlabel 'f_n / <f_n>'\nset ylabel 'probability density'\n"
       "plot 'force_distribution.csv' using (column('axial_strain') == "
    << number(r.front().row.axial_strain) << " ? column('bin_mid') : NaN):(column('pdf')) with linespoints title 'axial strain "
    << percent(r.front().row.axial_strain) << "', '' using (column('axial_strain') == " << number(r.back().row.axial_strain)
    << " ? column('bin_mid') : NaN):(column('pdf')) with linespoints title 'axial strain " << percent(r.back().row.axial_strain) << "'\n";
  return g.str();
}

}  // namespace

std::vector<std::pair<std::string, std::vector<double>>> fabric_columns(const std::vector<FabricRecord>& records) {
  std::vector<std::pair<std::string, std::vector<double>>> out;
  for (const Column& c : kColumns) {
    std::vector<double> v;
    for (const FabricRecord& r : records) v.push_back(c.value(r));
    out.emplace_back(c.name, std::move(v));
  }
  return out;
}

std::vector<std::string> write_fabric_outputs(const std::string& dir, const FabricRecorder& recorder, bool plots) {
  const std::vector<FabricRecord>& records = recorder.records();
  const FabricOptions& o = recorder.options();
  const std::filesystem::path d(dir);
  std::vector<std::string> files;
  std::ostringstream csv;
  for (const Column& c : kColumns) csv << (&c == kColumns ? "" : ",") << c.name;
  csv << "\n";
  for (const FabricRecord& r : records) {
    for (const Column& c : kColumns) csv << (&c == kColumns ? "" : ",") << number(c.value(r));
    csv << "\n";
  }
  write_text_atomically((d / "fabric.csv").string(), csv.str());
  files.push_back((d / "fabric.csv").string());

  std::ostringstream rose;
  rose << "axial_strain,polar_bin,cos_theta_hi,cos_theta_lo,azimuth_bin,azimuth_lo_deg,azimuth_hi_deg,count,density_over_isotropic,mean_fn_n\n";
  const double bin_solid_angle = 2.0 * kPi / (o.rose_polar_bins * o.rose_azimuth_bins);
  for (const FabricRecord& r : records)
    for (int p = 0; p < o.rose_polar_bins; ++p)
      for (int q = 0; q < o.rose_azimuth_bins; ++q) {
        const size_t b = static_cast<size_t>(p * o.rose_azimuth_bins + q);
        const long n = r.snapshot.rose_count[b];
        const double density = r.snapshot.all.contacts ? n / static_cast<double>(r.snapshot.all.contacts) / bin_solid_angle * 2.0 * kPi : 0.0;
        rose << number(r.row.axial_strain) << "," << p << "," << number(1.0 - static_cast<double>(p) / o.rose_polar_bins) << ","
             << number(1.0 - static_cast<double>(p + 1) / o.rose_polar_bins) << "," << q << "," << number(360.0 * q / o.rose_azimuth_bins)
             << "," << number(360.0 * (q + 1) / o.rose_azimuth_bins) << "," << n << "," << number(density) << ","
             << number(r.snapshot.rose_mean_force_n[b]) << "\n";
      }
  write_text_atomically((d / "fabric_rose.csv").string(), rose.str());
  files.push_back((d / "fabric_rose.csv").string());

  std::ostringstream forces;
  forces << "axial_strain,bin_lo,bin_hi,bin_mid,count,pdf\n";
  for (const FabricRecord& r : records) {
    const double total = static_cast<double>(r.snapshot.all.contacts);
    for (size_t b = 0; b < r.snapshot.force_histogram.size(); ++b) {
      const double lo = b * o.force_bin_width, hi = lo + o.force_bin_width;
      forces << number(r.row.axial_strain) << "," << number(lo) << "," << number(hi) << "," << number(0.5 * (lo + hi)) << ","
             << r.snapshot.force_histogram[b] << "," << number(r.snapshot.force_histogram[b] / total / o.force_bin_width) << "\n";
    }
  }
  write_text_atomically((d / "force_distribution.csv").string(), forces.str());
  files.push_back((d / "force_distribution.csv").string());

  if (plots && !records.empty()) {
    write_text_atomically((d / "fabric.gp").string(), plot_script(recorder));
    run_gnuplot(dir, "fabric.gp");
    for (const char* f : {"fabric.gp", "anisotropy.svg", "rose.svg", "forces.svg"}) files.push_back((d / f).string());
  }
  return files;
}

}  // namespace demcal
