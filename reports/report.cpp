#include "report.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <stdexcept>
#include <toml++/toml.h>

#include "plotting.hpp"
#include "run_h5.hpp"
#include "run_files.hpp"

namespace fs = std::filesystem;

namespace demcal {

namespace {

std::string g(double x, int digits = 4) { return std::isfinite(x) ? fmt::format("{:.{}g}", x, digits) : "n/a"; }

// Interpolates a curve column onto a strain grid (linear; NaN beyond the curve's end).
std::vector<double> on_grid(const std::vector<CurveRow>& curve, int column, const std::vector<double>& grid) {
  std::vector<double> out;
  size_t k = 0;
  for (double e : grid) {
    while (k + 1 < curve.size() && curve[k + 1].axial_strain < e) ++k;
    if (k + 1 >= curve.size() || curve.empty()) { out.push_back(NAN); continue; }
    const CurveRow& a = curve[k];
    const CurveRow& b = curve[k + 1];
    const double t = b.axial_strain > a.axial_strain ? (e - a.axial_strain) / (b.axial_strain - a.axial_strain) : 0.0;
    out.push_back(curve_value(a, column) + std::clamp(t, 0.0, 1.0) * (curve_value(b, column) - curve_value(a, column)));
  }
  return out;
}

void write_file(const fs::path& p, const std::string& text) { write_text_atomically(p.string(), text); }

// Replicate: q and eps_v against eps_a for every seed, and their mean on a common strain grid.
std::vector<std::string> replicate_plots(const fs::path& dir, const std::vector<StoredRun>& runs, const Registry& reg,
                                         std::string& script) {
  std::string curves;
  std::vector<std::vector<CurveRow>> all;
  double end = INFINITY;
  for (const StoredRun& r : runs) {
    if (!r.outcome.ok()) continue;
    RunFile f = read_run_h5(reg.curve_path(r.key));
    curves += fmt::format("# seed {}\n", r.seed);
    for (const CurveRow& row : f.curve)
      curves += fmt::format("{:.6g} {:.6g} {:.6g}\n", 100 * row.axial_strain, 1e-3 * row.q_pa, 100 * row.volumetric_strain);
    curves += "\n\n";
    end = std::min(end, f.curve.empty() ? 0.0 : f.curve.back().axial_strain);
    all.push_back(std::move(f.curve));
  }
  if (all.empty()) return {};
  std::vector<double> grid;
  for (int k = 0; 0.0025 * k <= end + 1e-12; ++k) grid.push_back(0.0025 * k);
  std::vector<double> q_mean(grid.size(), 0), ev_mean(grid.size(), 0);
  for (const auto& c : all) {
    auto q = on_grid(c, col_q_pa, grid), ev = on_grid(c, col_volumetric_strain, grid);
    for (size_t i = 0; i < grid.size(); ++i) q_mean[i] += q[i] / all.size(), ev_mean[i] += ev[i] / all.size();
  }
  std::string mean = "# axial_strain_pct q_kpa volumetric_strain_pct (mean over seeds)\n";
  for (size_t i = 0; i < grid.size(); ++i)
    if (std::isfinite(q_mean[i])) mean += fmt::format("{:.6g} {:.6g} {:.6g}\n", 100 * grid[i], 1e-3 * q_mean[i], 100 * ev_mean[i]);
  write_file(dir / "curves.dat", curves);
  write_file(dir / "mean_curve.dat", mean);
  const int n = static_cast<int>(all.size());
  script += gnuplot_preamble();
  script += fmt::format(
      "set output 'q_eps.svg'\nset xlabel 'axial strain (%)'\nset ylabel 'deviator stress q (kPa)'\n"
      "set key bottom right\nplot for [i=0:{}] 'curves.dat' index i using 1:2 with lines lc rgb '#a0a0c0' notitle, \\\n"
      "  'mean_curve.dat' using 1:2 with lines lw 3 lc rgb '#1040a0' title 'mean of {} seeds'\n",
      n - 1, n);
  script += fmt::format(
      "set output 'ev_eps.svg'\nset ylabel 'volumetric strain (%, compression positive)'\nset key top right\n"
      "plot for [i=0:{}] 'curves.dat' index i using 1:3 with lines lc rgb '#a0a0c0' notitle, \\\n"
      "  'mean_curve.dat' using 1:3 with lines lw 3 lc rgb '#1040a0' title 'mean of {} seeds'\n",
      n - 1, n);
  return {"q_eps.svg", "ev_eps.svg"};
}

// Cov-study: cov_ci against N with the threshold (Jimenez Fig. 2a/3a) and mean with its 95 %
// interval against N (Fig. 2b/3b), for E0 and q_ult.
std::vector<std::string> cov_plots(const fs::path& dir, const std::vector<QuantityStats>& stats, double threshold,
                                   std::string& script) {
  std::vector<std::string> files;
  script += gnuplot_preamble();
  // A tic at each size studied, and the sizes a little inside the frame (a log axis narrower
  // than a decade would otherwise show no tic between its ends).
  std::set<long> sizes;
  for (const QuantityStats& s : stats) sizes.insert(static_cast<long>(s.particles));
  std::string tics;
  for (long n : sizes) tics += (tics.empty() ? "" : ", ") + std::to_string(n);
  script += "set logscale x\nset xlabel 'particles N'\n";
  if (!sizes.empty())
    script += fmt::format("set xrange [{:.6g}:{:.6g}]\nset xtics ({})\n", *sizes.begin() / 1.15, *sizes.rbegin() * 1.15, tics);
  struct Shown {
    const char* quantity;
    const char* name;   // for the cov axis
    const char* label;  // with its unit, for the mean axis
  };
  const Shown shown[] = {{"E0_pa", "E_0", "E_0 (MPa)"}, {"q_ult_pa", "q_{ult}", "q_{ult} (kPa)"}};
  for (const auto& [q, name, label] : shown) {
    const double scale = std::string(q) == "E0_pa" ? 1e-6 : 1e-3;
    std::string data = "# N cov_ci_pct mean halfwidth95 (scaled to the plot's unit)\n";
    for (const QuantityStats& s : stats)
      if (s.quantity == q && std::isfinite(s.stats.mean))
        data += fmt::format("{} {:.6g} {:.6g} {:.6g}\n", s.particles, 100 * s.stats.cov_ci, scale * s.stats.mean,
                            std::isfinite(s.stats.halfwidth95) ? scale * s.stats.halfwidth95 : 0.0);
    const std::string base = std::string(q) == "E0_pa" ? "E0" : "q_ult";
    write_file(dir / ("cov_" + base + ".dat"), data);
    script += fmt::format(
        "set output 'cov_{0}.svg'\nset ylabel 'cov_{{ci}} of {1} (%)'\nset yrange [0:*]\nset key top right\n"
        "plot 'cov_{0}.dat' using 1:2 with linespoints pt 7 lw 2 title 'cov_{{ci}} = t S / (sqrt(n) mean)', \\\n"
        "  {2} with lines dt 2 lw 2 lc rgb '#c02020' title 'threshold {2} %'\n",
        base, name, 100 * threshold);
    script += fmt::format(
        "set output 'mean_{0}.svg'\nset ylabel '{1}'\nset yrange [*:*]\nset key bottom right\n"
        "plot 'cov_{0}.dat' using 1:3:4 with yerrorbars pt 7 lw 2 title 'mean and 95 % interval', "
        "'' using 1:3 with lines notitle\n",
        base, label);
    files.push_back("cov_" + base + ".svg");
    files.push_back("mean_" + base + ".svg");
  }
  return files;
}

std::string stats_table(const std::vector<QuantityStats>& stats, bool with_n) {
  std::string t = with_n ? "| N | quantity | n | mean | sd | 95 % halfwidth | cov_ci | cov_classic |\n|---|---|---|---|---|---|---|---|\n"
                         : "| quantity | n | mean | sd | 95 % halfwidth | cov_ci | cov_classic |\n|---|---|---|---|---|---|---|\n";
  for (const QuantityStats& q : stats) {
    const SampleStats& s = q.stats;
    if (with_n) t += fmt::format("| {} ", q.particles);
    t += fmt::format("| {} | {} | {} | {} | {} | {} | {} |\n", q.quantity, s.n, g(s.mean), g(s.sd), g(s.halfwidth95),
                     std::isfinite(s.cov_ci) ? fmt::format("{:.2f} %", 100 * s.cov_ci) : "n/a",
                     std::isfinite(s.cov_classic) ? fmt::format("{:.2f} %", 100 * s.cov_classic) : "n/a");
  }
  return t;
}

}  // namespace

std::vector<std::string> write_study_report(const std::string& dir_s, const StudyInfo& info,
                                            const std::vector<StoredRun>& runs, const Registry& registry) {
  const fs::path dir(dir_s);
  const std::vector<QuantityStats> stats = study_stats(runs);
  const bool cov = info.kind == "cov-study";
  std::string script = "# Draws the plots of report.md: run `gnuplot plots.gp` in this folder.\n";
  std::vector<std::string> plots = cov ? cov_plots(dir, stats, info.threshold, script) : replicate_plots(dir, runs, registry, script);
  write_file(dir / "plots.gp", script);
  if (!plots.empty()) run_gnuplot(dir.string(), "plots.gp");

  long failed = 0;
  for (const StoredRun& r : runs) failed += !r.outcome.ok();
  std::string md = fmt::format("# demcal {}\n\n", info.kind);
  md += fmt::format("- spec: `{}`\n- physics id: {}\n- runs: {} ({} failed; a failed run or fit is left out of the "
                    "statistics, so n can be smaller than the number of seeds)\n- database: `{}`\n\n",
                    info.spec_path, info.physics_id, runs.size(), failed, info.db_path);
  md += fmt::format("Reproduce the study (stored runs are reused, missing ones simulated):\n\n```sh\n{}\n```\n\n", info.command);
  md += fmt::format("Rebuild this report and its plots from the database: `demcal report {}`; redraw the plots only: "
                    "`gnuplot plots.gp` in this folder.\n\n",
                    dir.string());
  md += "Statistics over seeds: mean, unbiased standard deviation S, Student-t 95 % halfwidth t(0.975, n-1) S / sqrt(n), "
        "cov_ci = halfwidth / mean (the CoV of Jiménez et al.), cov_classic = S / mean.\n\n";
  if (cov) {
    const CriticalSize c = critical_cell_size(stats, info.quantities, info.threshold);
    md += "## How many particles are needed?\n\n";
    std::string names;
    for (const auto& q : info.quantities) names += (names.empty() ? "" : ", ") + q;
    md += c.overall ? fmt::format("**N_c = {}**: the smallest tested N from which cov_ci of {} stays below {:.3g} % for it and "
                                  "every larger tested N.\n\n",
                                  *c.overall, names, 100 * info.threshold)
                    : fmt::format("**No tested N qualifies**: cov_ci of {} does not stay below {:.3g} % up to the largest "
                                  "tested N. Test larger cells or more seeds.\n\n",
                                  names, 100 * info.threshold);
    md += "| quantity | critical N |\n|---|---|\n";
    for (size_t i = 0; i < c.quantities.size(); ++i)
      md += fmt::format("| {} | {} |\n", c.quantities[i], c.per_quantity[i] ? std::to_string(*c.per_quantity[i]) : "none");
    md += "\n";
  }
  md += "## Plots\n\n";
  for (const std::string& p : plots) md += fmt::format("![{}]({})\n\n", p, p);
  md += "## Statistics\n\n" + stats_table(stats, cov) + "\n";
  md += "Per-run rows: `runs.csv`; tables: `" + std::string(cov ? "cov.csv" : "stats.csv") + "`" +
        (cov ? ", `critical.json`" : "") + ".\n";
  write_file(dir / "report.md", md);
  return plots;
}

std::optional<long> write_study_outputs(const std::string& dir_s, const StudyInfo& info, const std::vector<StoredRun>& runs,
                                        const Registry& registry) {
  const fs::path dir(dir_s);
  const auto stats = study_stats(runs);
  write_file(dir / "runs.csv", runs_csv(runs));
  std::optional<long> critical;
  if (info.kind == "cov-study") {
    write_file(dir / "cov.csv", stats_csv(stats, true));
    const CriticalSize c = critical_cell_size(stats, info.quantities, info.threshold);
    write_file(dir / "critical.json", critical_json(c));
    critical = c.overall;
  } else {
    write_file(dir / "stats.csv", stats_csv(stats, false));
  }
  write_study_report(dir_s, info, runs, registry);
  return critical;
}

void write_study_file(const std::string& dir, const StudyInfo& info, const std::vector<StoredRun>& runs) {
  toml::table t;
  t.insert("kind", info.kind);
  t.insert("command", info.command);
  t.insert("spec", info.spec_path);
  t.insert("physics_id", info.physics_id);
  t.insert("db", info.db_path);
  t.insert("threshold", info.threshold);
  toml::array q, keys;
  for (const auto& s : info.quantities) q.push_back(s);
  for (const auto& r : runs) keys.push_back(r.key);
  t.insert("quantities", q);
  t.insert("run_keys", keys);
  std::ostringstream s;
  s << "# The study in this folder, for `demcal report`.\n" << t << "\n";
  write_text_atomically((fs::path(dir) / "study.toml").string(), s.str());
}

StudyFile read_study_file(const std::string& dir) {
  const std::string path = (fs::path(dir) / "study.toml").string();
  toml::table t;
  try {
    t = toml::parse_file(path);
  } catch (const toml::parse_error& e) {
    throw std::runtime_error(path + ": cannot read the study file: " + std::string(e.description()));
  }
  StudyFile f;
  f.info.kind = t["kind"].value_or(std::string());
  f.info.command = t["command"].value_or(std::string());
  f.info.spec_path = t["spec"].value_or(std::string());
  f.info.physics_id = t["physics_id"].value_or(t["engine_version"].value_or(std::string()));  // older study files
  f.info.db_path = t["db"].value_or(std::string());
  f.info.threshold = t["threshold"].value_or(0.05);
  if (auto* a = t["quantities"].as_array())
    for (auto& v : *a) f.info.quantities.push_back(v.value_or(std::string()));
  if (auto* a = t["run_keys"].as_array())
    for (auto& v : *a) f.run_keys.push_back(v.value_or(std::string()));
  if (f.info.kind.empty() || f.info.db_path.empty()) throw std::runtime_error(path + ": missing kind or db");
  return f;
}

}  // namespace demcal
