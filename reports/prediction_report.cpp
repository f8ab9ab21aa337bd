#include "prediction_report.hpp"

#include <fmt/format.h>

#include <cmath>
#include <filesystem>

#include "plotting.hpp"
#include "run_files.hpp"

namespace fs = std::filesystem;

namespace demcal {

namespace {
// Log summaries are printed as their values (q_peak in Pa, not its log).
std::string summary_label(const std::string& name) { return name.rfind("log_", 0) == 0 ? name.substr(4) : name; }
std::string summary_value(const std::string& name, double v) { return fmt::format("{:.4g}", name.rfind("log_", 0) == 0 ? std::exp(v) : v); }

std::vector<std::string> write_report_text(const fs::path& dir, const std::string& md, const std::vector<std::string>& plots) {
  write_text_atomically((dir / "report.md").string(), md);
  return plots;
}

std::string emulated_section(const PredictionReport& r) {
  if (r.emulator_path.empty()) return "";
  std::string md = fmt::format(
      "## The emulators at each target's conditions\n\n"
      "From `{}`: the calibration's emulators over the parameters and the test conditions, read at each target's own, "
      "at 1,000 posterior draws with one specimen's packing noise: the 5, 50 and 95 % of the predictive. No DEM run "
      "enters these intervals; the DEM runs above are the check, and the last column counts those that fall inside. "
      "A target outside the calibrated range of a condition is extrapolated, and marked.\n\n"
      "| target | conditions | summary | lab | 5 % | 50 % | 95 % | lab inside | DEM runs inside |\n|---|---|---|---|---|---|---|---|---|\n",
      r.emulator_path);
  int inside = 0, total = 0, dem_inside = 0, dem_total = 0;
  for (const EmulatedTargetRow& t : r.emulated)
    for (const EmulatedSummaryRow& s : t.summaries) {
      const bool in = s.lab >= s.q05 && s.lab <= s.q95;
      inside += in, total += 1, dem_inside += s.dem_inside, dem_total += s.dem_runs;
      md += fmt::format("| `{}` | {}{} | {} | {} | {} | {} | {} | {} | {} |\n", lab_file_label(t.file), t.conditions,
                        t.extrapolated ? " (extrapolated)" : "", summary_label(s.name), summary_value(s.name, s.lab),
                        summary_value(s.name, s.q05), summary_value(s.name, s.q50), summary_value(s.name, s.q95), in ? "yes" : "**no**",
                        s.dem_runs ? fmt::format("{} of {}", s.dem_inside, s.dem_runs) : std::string("no runs"));
    }
  md += fmt::format("\nThe lab's value lies inside the emulators' 90 % interval for {} of {} summaries", inside, total);
  if (dem_total) md += fmt::format("; {} of {} DEM check values do ({:.0f} %)", dem_inside, dem_total, 100.0 * dem_inside / dem_total);
  return md + ".\n\n";
}
}  // namespace

std::vector<std::string> write_prediction_report(const std::string& dir_s, const PredictionReport& r) {
  const fs::path dir(dir_s);
  std::string script = std::string("# Draws the plots of report.md: run `gnuplot prediction_plots.gp` in this folder.\n") + gnuplot_preamble();
  const std::vector<std::string> plots = band_plots(dir_s, r.bands, "posterior draws", script);
  write_text_atomically((dir / "prediction_plots.gp").string(), script);
  run_gnuplot(dir.string(), "prediction_plots.gp");

  std::string md = "# Prediction from a posterior\n\n";
  md += fmt::format("Reproduce: `{}`  \nSpec `{}`, physics id `{}`{}.  \n", r.command, r.spec_path, r.physics_id,
                    r.db_path.empty() ? std::string() : fmt::format(", run database `{}`", r.db_path));
  if (r.draws.empty()) {
    md += fmt::format("No DEM runs: the emulators of `{}` alone.\n\n", r.posterior_path);
    return write_report_text(dir, md + emulated_section(r), plots);
  }
  md += "Redraw the plots: `gnuplot prediction_plots.gp` in this folder.\n\n";
  size_t ok = 0;
  for (const std::string& s : r.draw_status) ok += s == "ok";
  md += fmt::format("DEM runs at {} draws of `{}` (evenly spaced through its chains, new seeds), {} of them usable: {} "
                    "simulations, {} simulated now, the rest from the database. The band is the 5 to 95 % range of the runs "
                    "at each lab strain: it holds the posterior's parameter uncertainty and the packing noise of one specimen.\n\n",
                    r.draws.size(), r.posterior_path, ok, r.simulated + r.cached, r.simulated, r.cached);
  if (r.has_density) {
    const PredictionDensity& d = r.density;
    md += fmt::format("Density from the spec's `triaxial.relative_density` = {:.3g} alone: e_min {:.4f} and e_max {:.4f} "
                      "(compaction at 0 and 90 degrees), target e {:.4f}, compaction friction {:.3f} degrees (e reached "
                      "{:.4f}), as `demcal calibrate-density` finds it.\n\n",
                      d.relative_density, d.e_min, d.e_max, d.target_void_ratio, d.phi_iso_deg, d.e_reached);
  }
  md += "| target | confining (kPa) | runs | q points inside the 90 % band | eps_v points inside |\n|---|---|---|---|---|\n";
  for (const BayesBandPlot& b : r.bands)
    md += fmt::format("| `{}` | {:g} | {} | {:.0f} % | {} |\n", lab_file_label(b.file), 1e-3 * b.confining_pa, b.runs,
                      100 * b.q_coverage, b.ev_lab.empty() ? std::string("n/a") : fmt::format("{:.0f} %", 100 * b.ev_coverage));
  md += "\n";
  md += emulated_section(r) + r.target_states_md + "## Draws\n\n| run |";
  for (const std::string& n : r.parameter_names) md += fmt::format(" `{}` |", n);
  md += " status |\n|---|";
  for (size_t j = 0; j < r.parameter_names.size(); ++j) md += "---|";
  md += "---|\n";
  for (size_t k = 0; k < r.draws.size(); ++k) {
    md += fmt::format("| {} |", k + 1);
    for (double x : r.draws[k]) md += fmt::format(" {:.5g} |", x);
    md += fmt::format(" {} |\n", k < r.draw_status.size() ? r.draw_status[k] : "");
  }
  md += "\n## Plots\n\n";
  for (const std::string& p : plots) md += fmt::format("![{0}]({0})\n", p);
  return write_report_text(dir, md, plots);
}

}  // namespace demcal
