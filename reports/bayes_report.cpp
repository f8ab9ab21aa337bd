#include "bayes_report.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <filesystem>

#include "plotting.hpp"
#include "run_files.hpp"

namespace fs = std::filesystem;

namespace demcal {

namespace {
std::string g(double x) { return std::isfinite(x) ? fmt::format("{:.4g}", x) : "n/a"; }

// The corner plot's axes: the 90 % interval widened by its own width each side, inside the box.
double zoom_low(const BayesParameterRow& p) {
  if (p.log_scale) return std::max(p.lower, p.q05 * std::pow(p.q05 / p.q95, 1.0));
  return std::max(p.lower, p.q05 - (p.q95 - p.q05));
}
double zoom_high(const BayesParameterRow& p) {
  if (p.log_scale) return std::min(p.upper, p.q95 * std::pow(p.q95 / p.q05, 1.0));
  return std::min(p.upper, p.q95 + (p.q95 - p.q05));
}

// gnuplot labels a log axis at powers of ten only, so an axis over less than a decade would carry
// no number: four tics instead, evenly in the log, labelled at three significant digits with an SI
// prefix (21.9M, not 2.19e+07, so that they fit under a panel).
std::string log_tics(char axis, double lo, double hi) {
  std::vector<double> at;
  for (int k = 0; k < 4; ++k) {
    const double v = std::stod(fmt::format("{:.3g}", lo * std::pow(hi / lo, (k + 0.5) / 4)));
    if (at.empty() || v != at.back()) at.push_back(v);
  }
  std::string t;
  for (double v : at) {
    const int e3 = std::clamp(static_cast<int>(std::floor(std::log10(v) / 3)), -4, 4);
    const char* prefix[] = {"p", "n", "u", "m", "", "k", "M", "G", "T"};
    t += fmt::format("{}\"{:.3g}{}\" {:g}", t.empty() ? "" : ", ", v / std::pow(10.0, 3 * e3), prefix[e3 + 4], v);
  }
  return fmt::format("set {}tics ({})\n", axis, t);
}

// A corner plot from posterior_samples.csv: histograms on the diagonal (bins in the parameter's
// scale), thinned draws below it, the MAP marked.
std::string corner_script(const std::vector<BayesParameterRow>& ps) {
  const size_t d = ps.size();
  std::string s = fmt::format(
      "set output 'corner.svg'\nset terminal svg size {0},{0} dynamic font 'sans,11' background rgb 'white'\n"
      "set datafile separator ','\nunset key\nset multiplot layout {1},{1}\n",
      260 * d + 40, d);
  for (size_t i = 0; i < d; ++i)
    for (size_t j = 0; j < d; ++j) {
      const BayesParameterRow &pi = ps[i], &pj = ps[j];
      if (j > i) {
        s += "set multiplot next\n";
        continue;
      }
      s += "unset logscale\nset xtics autofreq\nset ytics autofreq\n";
      s += fmt::format("set xlabel '{}' noenhanced\n", pj.name);
      s += fmt::format("set xrange [{:.8g}:{:.8g}]\n", zoom_low(pj), zoom_high(pj));
      if (pj.log_scale) s += "set logscale x\n" + log_tics('x', zoom_low(pj), zoom_high(pj));
      else s += "set format x '% h'\n";
      if (i == j) {
        const double w = (pj.log_scale ? std::log(zoom_high(pj) / zoom_low(pj)) : zoom_high(pj) - zoom_low(pj)) / 30;
        const std::string x = pj.log_scale ? fmt::format("log(${})", j + 3) : fmt::format("${}", j + 3);
        const std::string lo = pj.log_scale ? fmt::format("log({:.8g})", zoom_low(pj)) : fmt::format("{:.8g}", zoom_low(pj));
        const std::string centre = fmt::format("(floor(({} - {}) / {:.8g}) + 0.5) * {:.8g} + {}", x, lo, w, w, lo);
        s += "set ylabel 'draws'\nset yrange [0:*]\nset style fill solid 0.5\n";
        s += fmt::format("set arrow 1 from {0:.8g}, graph 0 to {0:.8g}, graph 1 nohead lc rgb '#c02020' lw 2\n", pj.map);
        s += fmt::format("plot 'posterior_samples.csv' every ::1 using ({}):(1.0) smooth frequency with boxes lc rgb '#4060b0'\n",
                         pj.log_scale ? "exp(" + centre + ")" : centre);
        s += "unset arrow 1\n";
      } else {
        s += fmt::format("set ylabel '{}' noenhanced\nset yrange [{:.8g}:{:.8g}]\n", pi.name, zoom_low(pi), zoom_high(pi));
        if (pi.log_scale) s += "set logscale y\n" + log_tics('y', zoom_low(pi), zoom_high(pi));
        s += fmt::format(
            "plot 'posterior_samples.csv' every 10::1 using {}:{} with dots lc rgb '#4060b0', "
            "'+' using ({:.8g}):({:.8g}) with points pt 7 ps 1 lc rgb '#c02020'\n",
            j + 3, i + 3, pj.map, pi.map);
      }
      s += "set yrange [*:*]\nset format y '% h'\n";
    }
  return s + "unset multiplot\nset datafile separator whitespace\n" + gnuplot_preamble();
}
}  // namespace

std::vector<std::string> band_plots(const std::string& dir_s, const std::vector<BayesBandPlot>& bands, const std::string& runs_at,
                                     std::string& script) {
  const fs::path dir(dir_s);
  std::vector<std::string> plots;
  for (size_t t = 0; t < bands.size(); ++t) {
    const BayesBandPlot& b = bands[t];
    if (b.runs == 0) continue;
    const bool ev = !b.ev_lab.empty();
    // Strains in per cent; a shear box's displacements in mm.
    const double xs = b.shear_box ? 1e3 : 100, zs = b.shear_box ? 1e3 : 100;
    std::string data = b.shear_box ? "# shear_displacement_mm tau_lab_kpa q05 q50 q95 dz_lab_mm dz05 dz50 dz95 (posterior predictive, 90 % band)\n"
                                   : "# axial_strain_pct q_lab_kpa q05 q50 q95 ev_lab_pct ev05 ev50 ev95 (posterior predictive, 90 % band)\n";
    for (size_t i = 0; i < b.axial_strain.size(); ++i)
      data += fmt::format("{:.6g} {:.6g} {:.6g} {:.6g} {:.6g} {:.6g} {:.6g} {:.6g} {:.6g}\n", xs * b.axial_strain[i], 1e-3 * b.q_lab_pa[i],
                          1e-3 * b.q05[i], 1e-3 * b.q50[i], 1e-3 * b.q95[i], ev ? zs * b.ev_lab[i] : NAN, zs * b.ev05[i],
                          zs * b.ev50[i], zs * b.ev95[i]);
    const std::string name = fmt::format("predictive_{}", t + 1);
    write_text_atomically((dir / (name + ".dat")).string(), data);
    for (int col = 0; col < (ev ? 2 : 1); ++col) {
      const std::string plot = name + (col == 0 ? "_q" : "_ev");
      const char* ylabel = b.shear_box ? (col == 0 ? "shear stress (kPa)" : "vertical displacement (mm)")
                                       : (col == 0 ? "q (kPa)" : "volumetric strain (%)");
      script += fmt::format(
          "set output '{0}.svg'\nset xlabel '{11}'\nset ylabel '{1}'\nset key bottom right\n"
          "set title 'target {2} at {3:g} kPa: {4} DEM runs at {10}' noenhanced\n"
          "plot '{5}.dat' using 1:{6}:{7} with filledcurves lc rgb '#c8d4f0' title '90 % predictive band', \\\n"
          "  '' using 1:{8} with lines lw 3 lc rgb '#1040a0' title 'median', \\\n"
          "  '' using 1:{9} with points pt 7 lc rgb '#c02020' title 'lab'\nunset title\n",
          plot, ylabel, lab_file_label(b.file), 1e-3 * b.confining_pa,
          b.runs, name, col == 0 ? 3 : 7, col == 0 ? 5 : 9, col == 0 ? 4 : 8, col == 0 ? 2 : 6, runs_at,
          b.shear_box ? "shear displacement (mm)" : "axial strain (%)");
      plots.push_back(plot + ".svg");
    }
  }
  return plots;
}

std::vector<std::string> write_bayes_report(const std::string& dir_s, const BayesReport& r) {
  const fs::path dir(dir_s);
  std::string script = std::string("# Draws the plots of report.md: run `gnuplot bayes_plots.gp` in this folder.\n") + gnuplot_preamble();
  std::vector<std::string> plots = band_plots(dir.string(), r.bands, "posterior draws", script);

  std::string sob = "# label S1 S1_low S1_high ST ST_low ST_high (prior box)\n";
  for (const BayesSobolRow& s : r.sobol)
    if (s.domain == "prior")
      sob += fmt::format("\"{}: {}\" {:.5g} {:.5g} {:.5g} {:.5g} {:.5g} {:.5g}\n", s.output, s.parameter, s.s1, s.s1_low, s.s1_high,
                         s.st, s.st_low, s.st_high);
  write_text_atomically((dir / "sobol.dat").string(), sob);
  script +=
      "set output 'sobol.svg'\nset title 'Sobol indices over the prior box (emulator means), 95 % bootstrap bars'\n"
      "set style data histograms\nset style histogram errorbars gap 1 lw 1\nset style fill solid 0.6\n"
      "set yrange [0:1.05]\nset ylabel 'index'\nunset xlabel\nset xtics rotate by -35 noenhanced\nset key outside top center horizontal\n"
      "plot 'sobol.dat' using 2:3:4:xtic(1) title 'first order S1', '' using 5:6:7 title 'total ST'\n"
      "unset title\nset yrange [*:*]\nset xtics norotate enhanced\nset style data points\nset key inside bottom right vertical\n";
  plots.push_back("sobol.svg");
  script += corner_script(r.parameters);
  plots.push_back("corner.svg");
  write_text_atomically((dir / "bayes_plots.gp").string(), script);
  run_gnuplot(dir.string(), "bayes_plots.gp");

  std::string md = "# Bayesian calibration (calibrate-emulate-sample)\n\n";
  md += fmt::format("Reproduce: `{}`  \nSpec `{}`, physics id `{}`, run database `{}`.  \n", r.command, r.spec_path, r.physics_id, r.db_path);
  if (!r.blas.empty()) md += fmt::format("Emulators fitted with the BLAS in `{}`.  \n", r.blas);
  md += "Redraw the plots: `gnuplot bayes_plots.gp` in this folder.\n\n";
  md += "Method: Gaussian-process emulators (OpenTURNS kriging, Matérn 5/2, linear trend) of each curve summary, with the\n"
        "packing noise measured from replicate runs as their nugget and in the likelihood; MCMC on the emulated posterior\n"
        "(prior uniform on the box, in each parameter's scale); DEM runs added where posterior mass and emulator variance\n"
        "are both high. Intervals are posterior quantiles; the method's 90 % intervals cover the truth at their nominal rate\n"
        "on the analytic stand-in (`demcal_sbc`, docs/validation/calibration-coverage.md).\n\n";
  md += r.conditions_md;
  if (r.model_error)
    md += fmt::format("**Model error.** At the MAP the lab summaries are not reproduced within the packing noise and the emulator's\n"
                      "uncertainty (p = {:.2g}): no parameters in the box fit this curve; the posterior below is the nearest fit, not\n"
                      "an estimate to trust.\n\n", r.fit_p);
  md += "| parameter | box | mean +- sd | 90 % interval | median | MAP | R-hat | ESS | verdict |\n|---|---|---|---|---|---|---|---|---|\n";
  for (const BayesParameterRow& p : r.parameters)
    md += fmt::format("| `{}` | [{}, {}]{} | {} +- {} | [{}, {}] | {} | {} | {:.3f} | {:.0f} | {} |\n", p.name, g(p.lower), g(p.upper),
                      p.log_scale ? " log" : "", g(p.mean), g(p.sd), g(p.q05), g(p.q95), g(p.q50), g(p.map), p.rhat, p.ess,
                      p.identification);
  const std::string replicates_text =
      r.posterior_replicates > 0
          ? fmt::format("{} replicates at the box centre, a maximin design of {}, then {} replicates at the first posterior's median "
                        "that measured the noise, {} usable",
                        r.replicates, r.initial_runs, r.posterior_replicates, r.replicates_ok)
          : fmt::format("{} replicates at the box centre, {} usable; a maximin design of {}", r.replicates, r.replicates_ok, r.initial_runs);
  md += fmt::format("\nDEM runs: {} ({}; {} adaptive rounds), "
                    "{} simulations{}; {} posterior predictive simulations. Stop: {}.\n",
                    r.dem_runs, replicates_text, r.adaptive_rounds, r.simulations,
                    r.failed_runs ? fmt::format(", {} failed (in design.csv, left out of the fit)", r.failed_runs) : "",
                    r.predictive_simulations, r.stop_reason);
  md += fmt::format("MCMC: {} chains of {} draws after a pilot each (posterior_samples.csv).\n\n", r.chains, r.draws_per_chain);
  md += "## Checks\n\n";
  md += fmt::format("- Fit at the MAP: p = {:.3g} ({}).\n", r.fit_p,
                    r.model_error ? "model error" : "the lab summaries are within what the model gives");
  md += fmt::format("- Emulator: {:.0f} % of leave-one-out standardised residuals within +-3; emulator variance over the 90 % "
                    "highest-density draws at most {:.2f} of the packing noise.\n",
                    100 * r.loo_fraction_within_3, r.max_variance_ratio_hpd);
  for (const BayesBandPlot& b : r.bands)
    if (b.runs > 0)
      md += fmt::format("- Posterior predictive ({} DEM runs at posterior draws, new seeds): the 90 % band covers {:.0f} % of the lab q "
                        "points{} of `{}`.\n",
                        b.runs, 100 * b.q_coverage, b.ev_lab.empty() ? "" : fmt::format(" and {:.0f} % of its eps_v points", 100 * b.ev_coverage),
                        lab_file_label(b.file));
  md += "\n" + r.target_states_md + "## Summaries matched\n\n";
  if (!r.summaries_note.empty()) md += r.summaries_note + "\n\n";
  md += "| summary | lab | emulated at MAP +- emulator sd | packing noise sd (one run) |\n|---|---|---|---|\n";
  for (const BayesSummaryRow& s : r.summaries)
    md += fmt::format("| {} | {} | {} +- {} | {} |\n", s.name, g(s.observed), g(s.emulated_at_map), g(s.emulator_sd), g(s.noise_sd));
  md += "\n## Sensitivity (Sobol indices on the emulator means, 95 % bootstrap intervals)\n\n"
        "Over the prior box: what matters at all; over the posterior (its marginals, correlation dropped): what still drives the spread.\n\n"
        "| output | parameter | domain | S1 | ST |\n|---|---|---|---|---|\n";
  for (const BayesSobolRow& s : r.sobol)
    md += fmt::format("| {} | `{}` | {} | {} [{}, {}] | {} [{}, {}] |\n", s.output, s.parameter, s.domain, g(s.s1), g(s.s1_low),
                      g(s.s1_high), g(s.st), g(s.st_low), g(s.st_high));
  md += "\n## Plots\n\n";
  for (const std::string& p : plots) md += fmt::format("![{0}]({0})\n", p);
  write_text_atomically((dir / "report.md").string(), md);
  return plots;
}

}  // namespace demcal
