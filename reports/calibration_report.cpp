#include "calibration_report.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <filesystem>

#include "plotting.hpp"
#include "run_files.hpp"

namespace fs = std::filesystem;

namespace demcal {

namespace {
std::string g(double x) { return std::isfinite(x) ? fmt::format("{:.5g}", x) : "n/a"; }
}  // namespace

std::vector<std::string> write_calibration_report(const std::string& dir_s, const CalibrationReport& r) {
  const fs::path dir(dir_s);
  std::string script = std::string("# Draws the plots of report.md: run `gnuplot calibration_plots.gp` in this folder.\n") +
                       gnuplot_preamble();
  std::vector<std::string> plots;

  std::string hist = "# evaluation objective best_so_far stage\n";
  double best = INFINITY;
  for (size_t k = 0; k < r.objective_history.size(); ++k) {
    best = std::min(best, r.objective_history[k]);
    hist += fmt::format("{} {:.8g} {:.8g} {}\n", k + 1, r.objective_history[k], best, r.stages[k]);
  }
  write_text_atomically((dir / "objective.dat").string(), hist);
  script +=
      "set output 'objective.svg'\nset xlabel 'evaluation'\nset ylabel 'objective'\nset logscale y\nset key top right\n"
      "plot 'objective.dat' using 1:2 with points pt 7 title 'each evaluation', "
      "'' using 1:3 with steps lw 2 title 'best so far'\n"
      "unset logscale y\n";
  plots.push_back("objective.svg");

  // One plot per target and curve (q, and eps_v where the target has it; a shear box's tau and
  // rise against displacement, in mm): lab points, the best point's replica mean and its range.
  auto fit_plot = [&](size_t t, const std::string& name, const std::string& ylabel, double scale,
                      const std::vector<double>& lab, const std::vector<std::vector<double>>& replicas) {
    const CalibrationTargetPlot& tp = r.targets[t];
    const double x_scale = tp.shear_box ? 1e3 : 100;
    std::string data = std::string(tp.shear_box ? "# shear_displacement_mm" : "# axial_strain_pct") +
                       " lab mean min max (best point, over replicas; " + ylabel + ")\n";
    for (size_t i = 0; i < tp.axial_strain.size(); ++i) {
      double mean = 0, lo = INFINITY, hi = -INFINITY;
      for (const auto& rep : replicas) mean += rep[i] / replicas.size(), lo = std::min(lo, rep[i]), hi = std::max(hi, rep[i]);
      data += fmt::format("{:.6g} {:.6g} {:.6g} {:.6g} {:.6g}\n", x_scale * tp.axial_strain[i], scale * lab[i], scale * mean,
                          scale * lo, scale * hi);
    }
    write_text_atomically((dir / (name + ".dat")).string(), data);
    script += fmt::format(
        "set output '{0}.svg'\nset xlabel '{4}'\nset ylabel '{3}'\nset key bottom right\n"
        "set title 'target {1} at {2:g} kPa' noenhanced\n"
        "plot '{0}.dat' using 1:4:5 with filledcurves lc rgb '#c8d4f0' title 'replica range', \\\n"
        "  '' using 1:3 with lines lw 3 lc rgb '#1040a0' title 'best fit, replica mean', \\\n"
        "  '' using 1:2 with points pt 7 lc rgb '#c02020' title 'target'\nunset title\n",
        name, lab_file_label(tp.file), 1e-3 * tp.confining_pa, ylabel,
        tp.shear_box ? "shear displacement (mm)" : "axial strain (%)");
    plots.push_back(name + ".svg");
  };
  for (size_t t = 0; t < r.targets.size(); ++t) {
    const CalibrationTargetPlot& tp = r.targets[t];
    fit_plot(t, fmt::format("fit_{}", t + 1), tp.shear_box ? "shear stress (kPa)" : "q (kPa)", 1e-3, tp.q_lab_pa, tp.q_replicas_pa);
    if (!tp.ev_lab.empty() && tp.ev_replicas.size() == tp.q_replicas_pa.size())
      fit_plot(t, fmt::format("fit_{}_volumetric", t + 1),
               tp.shear_box ? "vertical displacement (mm)" : "volumetric strain (%, compression +)", tp.shear_box ? 1e3 : 100.0,
               tp.ev_lab, tp.ev_replicas);
  }
  write_text_atomically((dir / "calibration_plots.gp").string(), script);
  run_gnuplot(dir_s, "calibration_plots.gp");

  std::string md = "# demcal calibration\n\n";
  md += fmt::format("- spec: `{}`\n- physics id: {}\n- database: `{}`\n- {} evaluations, {} simulations run; {}\n\n",
                    r.spec_path, r.physics_id, r.db_path, r.objective_history.size(), r.simulations, r.status);
  md += fmt::format("Reproduce (stored runs are reused, missing ones simulated):\n\n```sh\n{}\n```\n\n", r.command);
  md += "Redraw the plots: `gnuplot calibration_plots.gp` in this folder.\n\n## Best parameters\n\n";
  md += "| parameter | value | 95 % interval | standard error, fit | standard error, packing noise | Jacobian step (of the box) | its noise share |\n"
        "|---|---|---|---|---|---|---|\n";
  for (size_t i = 0; i < r.parameter_names.size(); ++i) {
    const std::string linear = g(r.best[i] - r.interval_halfwidths[i]) + " to " + g(r.best[i] + r.interval_halfwidths[i]);
    std::string interval = linear;
    if (i >= r.verdicts.size()) {
      interval = "not available";
    } else if (const CalibrationReport::Verdict& v = r.verdicts[i]; v.name == "identified") {
      if (!v.notes.empty()) interval += " (" + v.notes + ")";
    } else {  // the verdict first; the linearised numbers only beside it
      interval = "**" + v.name + "** (";
      for (const std::string* part : {&v.reasons, &v.notes})
        if (!part->empty()) interval += *part + "; ";
      interval += "the linearised interval would be " + linear + ")";
    }
    auto at = [&](const std::vector<double>& v) { return i < v.size() ? g(v[i]) : std::string("-"); };
    md += fmt::format("| {} | {} | {} | {} | {} | {} | {} |\n", r.parameter_names[i], g(r.best[i]), interval, g(r.standard_errors[i]),
                      g(r.packing_standard_errors[i]), at(r.jacobian_steps), at(r.jacobian_noise_shares));
  }
  if (r.parameter_names.size() > 1 && !r.correlation.empty()) {
    md += "\nCorrelation of the estimates:\n\n|  |";
    for (const auto& n : r.parameter_names) md += " " + n + " |";
    md += "\n|---|";
    for (size_t j = 0; j < r.parameter_names.size(); ++j) md += "---|";
    md += "\n";
    for (size_t i = 0; i < r.parameter_names.size(); ++i) {
      md += "| " + r.parameter_names[i] + " |";
      for (size_t j = 0; j < r.parameter_names.size(); ++j) md += fmt::format(" {} |", g(r.correlation[i][j]));
      md += "\n";
    }
  }
  md += fmt::format(
      "\nObjective at the best point: {} (spread of the single-replica objective there: {}).\n\n"
      "Two kinds of uncertainty ({}):\n\n"
      "- **fit**: s^2 (J^T J)^-1 from Ceres' covariance of the residual Jacobian at the optimum, the residuals "
      "taken as independent: how sharply the curve pins the parameters given the misfit;\n"
      "- **packing noise**: how far the estimate moves when the packings are drawn again. The {} replicas' "
      "residual vectors (correlated along the curve, as packing noise is) are propagated through the "
      "least-squares solution (J^T J)^-1 J^T, with variance 1/{} + 1/{:g} (replicas, and the specimens or runs "
      "the target is the mean of).\n\n"
      "The interval is t(0.975, replicas - 1) x sqrt(fit^2 + packing^2). It says nothing about model error: "
      "if the model cannot reproduce the target at any parameters, the residual at the optimum shows it.\n\n"
      "The Jacobian is a forward difference. Its noise share is the part of each column that the replicas' own "
      "differences put down to packing noise; the step is doubled from the local stage's (up to 0.2 of the box) "
      "while that share is 0.25 or more, since a noisy column narrows the interval (by sqrt(1 - share)). At a "
      "share of 1 or more the parameter is not identified; it is not converged when the Gauss-Newton step from "
      "the estimate is longer than t x its packing standard error.\n\n",
      g(r.objective), g(r.objective_replica_sd), r.uncertainty_note, r.replicas, r.replicas, r.target_replicas);
  md += r.target_states_md + "## Plots\n\n";
  for (const std::string& p : plots) md += fmt::format("![{}]({})\n\n", p, p);
  md += "Tables: `evaluations.csv` (every evaluation), `best.json`.\n";
  write_text_atomically((dir / "report.md").string(), md);
  return plots;
}

}  // namespace demcal
