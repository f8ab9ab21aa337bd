#include "shear_box_report.hpp"

#include <nlohmann/json.hpp>

#include <fmt/format.h>

#include <filesystem>
#include <stdexcept>

#include "plotting.hpp"
#include "run_files.hpp"

namespace demcal {

void write_shear_box_outputs(const std::string& dir, const std::vector<ShearRow>& curve, const std::string& summary,
                             const ShearBoxOptions& o, const std::string& command, bool plot) {
  std::error_code ec;
  for (const char* f : {"shear_curve.csv", "shear.gp", "shear.svg"}) std::filesystem::remove(dir + "/" + f, ec);
  if (!curve.empty()) {
    std::string csv;
    for (int c = 0; c < kShearColumnCount; ++c) csv += std::string(c ? "," : "") + kShearColumnInfo[c].name;
    csv += "\n";
    for (const ShearRow& r : curve) {
      for (int c = 0; c < kShearColumnCount; ++c) csv += fmt::format("{}{:.17g}", c ? "," : "", r.*kShearColumnInfo[c].member);
      csv += "\n";
    }
    write_text_atomically(dir + "/shear_curve.csv", csv);
  }
  write_text_atomically(dir + "/summary.json", summary);
  if (!plot || curve.empty()) return;
  const ShearBoxMetrics m = shear_box_metrics(curve, o.normal_stress_pa);
  write_text_atomically(
      dir + "/shear.gp",
      fmt::format("# Reproduce the data with: {}\n{}set terminal svg size 760,760 dynamic font 'sans,13' background rgb 'white'\n"
                  "set output 'shear.svg'\nset datafile separator ','\n"
                  "set multiplot layout 2,1 title 'normal stress {:.4g} kPa: peak {:.4g} kPa ({:.1f} deg), residual {:.4g} kPa ({:.1f} deg)'\n"
                  "set xlabel 'shear displacement (mm)'\nset ylabel 'shear stress (kPa)'\nset key bottom right\n"
                  "plot 'shear_curve.csv' every ::1 using ($1*1e3):($3/1e3) with lines lw 2 lc rgb '#1f77b4' title 'across the shear plane (lower half)', \\\n"
                  "     '' every ::1 using ($1*1e3):($5/1e3) with lines lc rgb '#b0b0b0' title 'drive of the upper half'\n"
                  "set ylabel 'vertical displacement (mm)'\nset key top left\n"
                  "plot 'shear_curve.csv' every ::1 using ($1*1e3):($7*1e3) with lines lw 2 lc rgb '#d62728' title 'top plate (dilation +)'\n"
                  "unset multiplot\n",
                  command, gnuplot_preamble(), o.normal_stress_pa / 1e3, m.tau_peak_pa / 1e3, m.phi_peak_deg,
                  m.tau_residual_pa / 1e3, m.phi_residual_deg));
  run_gnuplot(dir, "shear.gp");
}

}  // namespace demcal
