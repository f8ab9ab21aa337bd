#include "sweep_report.hpp"

#include <fmt/format.h>

#include <cmath>
#include <set>
#include <filesystem>
#include <map>

#include "plotting.hpp"
#include "run_h5.hpp"
#include "run_files.hpp"
#include "study.hpp"

namespace fs = std::filesystem;

namespace demcal {

namespace {

std::string g(double x, int digits = 4) { return std::isfinite(x) ? fmt::format("{:.{}g}", x, digits) : "n/a"; }

void write_file(const fs::path& p, const std::string& text) { write_text_atomically(p.string(), text); }

struct Shown {
  const char* quantity;
  const char* label;
  double scale;
};
const Shown kShown[] = {{"E0_pa", "E_0 (MPa)", 1e-6},         {"E50_pa", "E_{50} (MPa)", 1e-6},
                        {"q_peak_pa", "q_{peak} (kPa)", 1e-3}, {"q_ult_pa", "q_{ult} (kPa)", 1e-3},
                        {"phi_peak_deg", "φ_{peak} (deg)", 1.0}, {"e0", "e_0 of the skeleton", 1.0}};

// The x coordinate of a point on the plots: axis 0's value when numeric, else its index.
double x_of(const SweepAxis& axis, size_t point) {
  const std::string& v = axis.values[point % axis.values.size()];
  char* end = nullptr;
  const double x = std::strtod(v.c_str(), &end);
  return end && *end == '\0' && end != v.c_str() ? x : static_cast<double>(point % axis.values.size());
}

// Groups of points that share the values of every axis but the first (one group for one axis).
size_t group_of(const std::vector<SweepAxis>& axes, size_t point) { return point / axes.front().values.size(); }
std::string group_title(const std::vector<SweepAxis>& axes, size_t group) {
  if (axes.size() < 2) return "";
  const auto v = sweep_point_values(axes, group * axes.front().values.size());
  std::string t;
  for (size_t a = 1; a < axes.size(); ++a) t += (t.empty() ? "" : ", ") + axes[a].key + " = " + v[a];
  return t;
}

// Dr = (e_max - e)/(e_max - e_min) with the point's own extremes.
double relative_density_of(const SweepDensity& d, double e) { return (d.e_max.mean - e) / (d.e_max.mean - d.e_min.mean); }

std::string density_csv(const std::vector<SweepAxis>& axes, const std::vector<SweepDensity>& densities) {
  std::string t = "point,";
  for (const auto& [key, value] : sweep_point_settings(axes, 0)) t += key + ",";
  t += "target_relative_density,e_min,e_min_halfwidth95,e_max,e_max_halfwidth95,target_void_ratio,phi_iso_deg,e_reached,"
       "e_reached_halfwidth95,relative_density_reached,seeds,compressions,compressions_from_database\n";
  for (const SweepDensity& d : densities) {
    t += fmt::format("{},", d.point);
    for (const auto& [key, value] : sweep_point_settings(axes, d.point)) t += csv_field(value) + ",";
    t += fmt::format("{},{},{},{},{},{},{},{},{},{},{},{},{}\n", csv_number(d.relative_density), csv_number(d.e_min.mean),
                     csv_number(d.e_min.halfwidth95), csv_number(d.e_max.mean), csv_number(d.e_max.halfwidth95),
                     csv_number(d.target_void_ratio), csv_number(d.phi_iso_deg), csv_number(d.e_reached.mean),
                     csv_number(d.e_reached.halfwidth95), csv_number(relative_density_of(d, d.e_reached.mean)), d.e_min.n,
                     d.compressions, d.reused);
  }
  return t;
}

}  // namespace

void write_sweep_outputs(const std::string& dir_s, const SweepInfo& info, const std::vector<SweepRun>& runs,
                         const Registry& registry) {
  const fs::path dir(dir_s);
  const auto& axes = info.axes;
  const std::vector<SweepPointStats> stats = sweep_stats(axes, runs, info.paired);
  write_file(dir / "points.csv", sweep_points_csv(axes, stats));
  write_file(dir / "runs.csv", sweep_runs_csv(axes, runs));
  const size_t points = sweep_point_count(axes);
  const size_t groups = points / axes.front().values.size();
  auto stat_of = [&](size_t p, const std::string& q) -> const SweepPointStats& {
    for (const SweepPointStats& s : stats)
      if (s.point == p && s.quantity == q) return s;
    throw std::logic_error("sweep: no statistics for " + q);
  };

  // Bilayer fits of a fouling.vci sweep, per group, on the paired E0 and E50 ratios.
  const bool vci_sweep = axes.front().key == "fouling.vci" && info.paired;
  std::map<std::pair<size_t, std::string>, BilayerFit> bilayer;
  if (vci_sweep)
    for (const char* q : {"E0_pa", "E50_pa"})
      for (size_t grp = 0; grp < groups; ++grp) {
        std::map<uint64_t, const StoredRun*> clean;
        for (const SweepRun& r : runs)
          if (r.point == grp * axes.front().values.size()) clean[r.run.seed] = &r.run;
        std::vector<double> vci, ratio;
        for (const SweepRun& r : runs) {
          if (group_of(axes, r.point) != grp || !r.run.outcome.ok() || !std::isfinite(r.run.scalars.vci)) continue;
          auto c = clean.find(r.run.seed);
          if (c == clean.end() || !c->second->outcome.ok()) continue;
          const auto member = find_run_scalar(q)->member;
          vci.push_back(r.run.scalars.vci);
          ratio.push_back(r.run.scalars.*member / c->second->scalars.*member);
        }
        bilayer[{grp, q}] = fit_bilayer(vci, ratio);
      }

  // ---- plot data and script ----
  std::string script = "# Draws the plots of report.md: run `gnuplot plots.gp` in this folder.\n";
  script += gnuplot_preamble();
  // The swept values are the x range's ends: pad it so that their points and bars stand off the frame.
  script += fmt::format("set xlabel '{}'\nset key top left\nset offsets graph 0.05, graph 0.05, 0, 0\n",
                        gnuplot_text(axes.front().key));
  std::vector<std::string> plots;
  std::set<std::string> unplotted;  // quantities no point has a value of (gnuplot refuses an empty plot)
  for (const Shown& sh : kShown) {
    bool any = false;
    for (size_t p = 0; p < groups * axes.front().values.size(); ++p) any = any || std::isfinite(stat_of(p, sh.quantity).stats.mean);
    if (!any) {
      unplotted.insert(sh.quantity);
      continue;
    }
    std::string data = fmt::format("# {} mean halfwidth95 ratio_mean ratio_halfwidth95 (scaled to the plot's unit; one block per group)\n",
                                   axes.front().key);
    for (size_t grp = 0; grp < groups; ++grp) {
      data += fmt::format("# group {}: {}\n", grp, group_title(axes, grp));
      for (size_t p = grp * axes.front().values.size(); p < (grp + 1) * axes.front().values.size(); ++p) {
        const SweepPointStats& s = stat_of(p, sh.quantity);
        if (!std::isfinite(s.stats.mean)) continue;
        data += fmt::format("{:.6g} {:.6g} {:.6g} {:.6g} {:.6g}\n", x_of(axes.front(), p), sh.scale * s.stats.mean,
                            std::isfinite(s.stats.halfwidth95) ? sh.scale * s.stats.halfwidth95 : 0.0, s.ratio.mean,
                            std::isfinite(s.ratio.halfwidth95) ? s.ratio.halfwidth95 : 0.0);
      }
      data += "\n\n";
    }
    const std::string base = sh.quantity;
    write_file(dir / (base + ".dat"), data);
    std::string plot;
    for (size_t grp = 0; grp < groups; ++grp)
      plot += fmt::format("{}'{}.dat' index {} using 1:2:3 with yerrorlines pt 7 lw 2 title '{}'", grp ? ", " : "plot ", base, grp,
                          groups > 1 ? gnuplot_text(group_title(axes, grp)) : "mean and 95 % interval");
    script += fmt::format("set output '{}.svg'\nset ylabel '{}'\n{}\n", base, sh.label, plot);
    plots.push_back(base + ".svg");
  }
  // Paired ratios with the bilayer curve.
  if (info.paired)
    for (const char* q : {"E0_pa", "E50_pa"}) {
      if (unplotted.count(q)) continue;
      const std::string base = std::string(q) + "_ratio";
      script += fmt::format("set output '{0}.svg'\nset ylabel '{1} / {1} at the first point (paired by seed)'\n", base,
                            q == std::string("E0_pa") ? "E_0" : "E_{50}");
      std::string plot;
      for (size_t grp = 0; grp < groups; ++grp)
        plot += fmt::format("{}'{}.dat' index {} using 1:4:5 with yerrorlines pt 7 lw 2 title 'paired ratio, 95 %{}'",
                            grp ? ", " : "plot ", q, grp, groups > 1 ? ", " + gnuplot_text(group_title(axes, grp)) : "");
      for (size_t grp = 0; grp < groups && vci_sweep; ++grp) {
        const BilayerFit& f = bilayer[{grp, q}];
        if (f.ok)
          plot += fmt::format(", [0:1] 1/(1 - x*(1 - 1/{:.6g})) with lines dt 2 lw 2 title 'Eq. 5, E_{{b+f}}/E_b = {:.3g}'",
                              f.saturated_ratio, f.saturated_ratio);
      }
      // Eq. 5 cannot rise above 1/(1 - VCI) whatever E_b+f: ratios beyond it are model error.
      if (vci_sweep) plot += ", 1/(1 - x) with lines dt 3 lw 1 lc rgb '#808080' title 'Eq. 5 with E_{b+f} infinite (its bound)'";
      script += plot + "\n";
      plots.push_back(base + ".svg");
    }
  // Mean q and eps_v against eps_a, one line per point.
  std::string curves;
  for (size_t p = 0; p < points; ++p) {
    std::vector<std::vector<CurveRow>> all;
    for (const SweepRun& r : runs)
      if (r.point == p && r.run.outcome.ok()) all.push_back(read_run_h5(registry.curve_path(r.run.key)).curve);
    std::string label;
    for (size_t a = 0; a < axes.size(); ++a) label += (a ? ", " : "") + axes[a].key + "=" + sweep_point_values(axes, p)[a];
    curves += "# " + label + "\n";
    if (!all.empty()) {
      size_t rows = all.front().size();
      for (const auto& c : all) rows = std::min(rows, c.size());
      for (size_t k = 0; k < rows; ++k) {
        double e = 0, qv = 0, ev = 0;
        for (const auto& c : all) e += c[k].axial_strain, qv += c[k].q_pa, ev += c[k].volumetric_strain;
        const double n = static_cast<double>(all.size());
        curves += fmt::format("{:.6g} {:.6g} {:.6g}\n", 100 * e / n, 1e-3 * qv / n, 100 * ev / n);
      }
    }
    curves += "\n\n";
  }
  write_file(dir / "curves.dat", curves);
  std::string q_plot, ev_plot;
  for (size_t p = 0; p < points; ++p) {
    std::string label;
    for (size_t a = 0; a < axes.size(); ++a) label += (a ? ", " : "") + axes[a].key + " = " + sweep_point_values(axes, p)[a];
    q_plot += fmt::format("{}'curves.dat' index {} using 1:2 with lines lw 2 title '{}'", p ? ", " : "plot ", p, gnuplot_text(label));
    ev_plot += fmt::format("{}'curves.dat' index {} using 1:3 with lines lw 2 title '{}'", p ? ", " : "plot ", p, gnuplot_text(label));
  }
  script += "set offsets 0, 0, 0, 0\nset output 'q_eps.svg'\nset xlabel 'axial strain (%)'\nset ylabel 'mean deviator stress q (kPa)'\nset key bottom right\n" +
            q_plot + "\nset output 'ev_eps.svg'\nset ylabel 'mean volumetric strain (%, compression positive)'\nset key top left\n" +
            ev_plot + "\n";
  plots.push_back("q_eps.svg");
  plots.push_back("ev_eps.svg");
  // Void-ratio extremes and the void ratios reached, against the first key (Kumara's Fig. 4).
  if (!info.densities.empty()) {
    write_file(dir / "density.csv", density_csv(axes, info.densities));
    std::string data = "# " + axes.front().key + " e_min hw e_max hw e_reached hw target_relative_density (one block per point group)\n";
    for (size_t grp = 0; grp < groups; ++grp) {
      data += fmt::format("# group {}: {}\n", grp, group_title(axes, grp));
      for (const SweepDensity& d : info.densities)
        if (group_of(axes, d.point) == grp)
          data += fmt::format("{:.6g} {:.6g} {:.6g} {:.6g} {:.6g} {:.6g} {:.6g} {:.6g}\n", x_of(axes.front(), d.point), d.e_min.mean,
                              d.e_min.halfwidth95, d.e_max.mean, d.e_max.halfwidth95, d.e_reached.mean, d.e_reached.halfwidth95,
                              d.relative_density);
      data += "\n\n";
    }
    write_file(dir / "density.dat", data);
    std::string plot = "plot 'density.dat' index 0 using 1:2:3 with yerrorlines pt 7 lw 2 title 'e_{min} (φ_{iso} = 0)', "
                       "'density.dat' index 0 using 1:4:5 with yerrorlines pt 5 lw 2 title 'e_{max} (φ_{iso} = 90 deg)'";
    for (size_t grp = 0; grp < groups; ++grp)
      plot += fmt::format(", 'density.dat' index {} using 1:6:7 with yerrorlines pt 9 lw 1 title 'e reached{}'", grp,
                          groups > 1 ? ", " + gnuplot_text(group_title(axes, grp)) : "");
    script += fmt::format("set offsets graph 0.05, graph 0.05, 0, 0\nset output 'void_ratios.svg'\nset xlabel '{}'\nset ylabel 'void ratio after isotropic compression'\n"
                          "set key top center\n{}\n", gnuplot_text(axes.front().key), plot);
    plots.push_back("void_ratios.svg");
  }
  write_file(dir / "plots.gp", script);
  run_gnuplot(dir.string(), "plots.gp");

  // ---- report.md ----
  long failed = 0;
  for (const SweepRun& r : runs) failed += !r.run.outcome.ok();
  std::string md = "# demcal sweep\n\n";
  std::string axes_text;
  for (const SweepAxis& a : axes) {
    std::string v;
    for (const std::string& x : a.values) v += (v.empty() ? "" : ", ") + x;
    axes_text += fmt::format("  - `{}`: {}\n", a.key, v);
    for (const LinkedKey& l : a.linked) {
      std::string lv;
      for (const std::string& x : l.values) lv += (lv.empty() ? "" : ", ") + x;
      axes_text += fmt::format("    - with `{}`: {}\n", l.key, lv);
    }
  }
  md += fmt::format("- spec: `{}`\n- physics id: {}\n- swept:\n{}- {} seeds per point, {}\n- runs: {} ({} failed; a failed run or "
                    "fit is left out, so n can be smaller than the seeds)\n- database: `{}`\n\n",
                    info.spec_path, info.physics_id, axes_text, info.seeds,
                    info.paired ? "paired: the same seeds at every point, so each point's run shares its sample with the first "
                                  "point's run of the same seed (for fouling.vci, the same compressed skeleton)"
                                : "unpaired: each point its own seeds (no ratios)",
                    runs.size(), failed, info.db_path);
  md += fmt::format("Reproduce the sweep (stored runs are reused, missing ones simulated):\n\n```sh\n{}\n```\n\n"
                    "Redraw the plots: `gnuplot plots.gp` in this folder. Tables: `points.csv` (per point and quantity), "
                    "`runs.csv` (per run).\n\n",
                    info.command);
  md += "Mean over seeds with the Student-t 95 % halfwidth t(0.975, n-1) S / sqrt(n). Ratios are to the first value of `" +
        axes.front().key + "`" + (axes.size() > 1 ? " at the same values of the other keys" : "") +
        ", seed by seed, with the same interval over the per-seed ratios.\n\n";
  for (const Shown& sh : kShown) {
    md += fmt::format("## {}\n\n", sh.quantity);
    md += unplotted.count(sh.quantity) ? std::string("No run has a value of it, so there is no plot.\n\n")
                                       : fmt::format("![{0}]({0}.svg)\n\n", sh.quantity);
    md += "| point |";
    for (const SweepAxis& a : axes) md += " " + a.key + " |";
    md += " n | mean | 95 % halfwidth | ratio to first (paired) |\n|---|";
    for (size_t a = 0; a < axes.size(); ++a) md += "---|";
    md += "---|---|---|---|\n";
    for (size_t p = 0; p < points; ++p) {
      const SweepPointStats& s = stat_of(p, sh.quantity);
      md += fmt::format("| {} |", p);
      for (const std::string& v : sweep_point_values(axes, p)) md += " " + v + " |";
      md += fmt::format(" {} | {} | {} | {} |\n", s.stats.n, g(s.stats.mean), g(s.stats.halfwidth95),
                        s.ratio.n ? fmt::format("{} ± {}", g(s.ratio.mean, 4), g(s.ratio.halfwidth95, 2)) : "n/a");
    }
    md += "\n";
  }
  if (info.paired) {
    md += "## Paired ratios\n\n";
    for (const char* q : {"E0_pa", "E50_pa"})
      if (!unplotted.count(q)) md += fmt::format("![{0}_ratio]({0}_ratio.svg)\n\n", q);
  }
  if (vci_sweep) {
    md += "## Bilayer model (Jiménez et al., Eq. 5)\n\n"
          "1/E_eq = VCI/E_b+f + (1 - VCI)/E_b, fitted to every fouled run's paired ratio E/E_clean at its achieved VCI: "
          "1/r - 1 = c VCI through the origin (GSL gsl_fit_mul), E_b+f/E_b = 1/(1 + c), with a Student-t 95 % interval on c "
          "carried through. Eq. 5 rises continuously and convexly; a threshold (no stiffening, then a steep rise) shows as "
          "ratios near 1 at low VCI that the fitted curve overshoots, and a large rmse.\n\n"
          "| group | modulus | fouled runs | E_b+f / E_b | 95 % interval | rmse of 1/r - 1 |\n|---|---|---|---|---|---|\n";
    for (const auto& [k, f] : bilayer)
      md += fmt::format("| {} | {} | {} | {} | {} | {} |\n", axes.size() > 1 ? group_title(axes, k.first) : "all", k.second, f.n,
                        f.ok ? g(f.saturated_ratio) : "n/a (" + f.message + ")",
                        f.ok ? fmt::format("[{}, {}]", g(f.ratio_lo), g(f.ratio_hi)) : "n/a", g(f.rmse, 3));
    md += "\n";
  }
  md += "## Curves\n\nThe mean over seeds of each point.\n\n![q_eps](q_eps.svg)\n\n![ev_eps](ev_eps.svg)\n\n";
  if (!info.densities.empty()) {
    md += "## Relative density\n\n"
          "Each point's compaction friction was found for its `triaxial.relative_density` as `demcal calibrate-density` does "
          "(Kumara et al.): e_min and e_max from compacting at phi_iso = 0 and 90 degrees, then GSL's Brent solver on "
          "e(phi_iso) = e_max - Dr (e_max - e_min), each e the mean over the point's seeds, the same seeds its runs use; the runs "
          "were compacted at that friction. The compressions are the database's `evaluations` (stage `density`): a rerun "
          "reads them back. `density.csv` has every number.\n\n![void_ratios](void_ratios.svg)\n\n"
          "| point |";
    for (const SweepAxis& a : axes) md += " " + a.key + " |";
    md += " e_min | e_max | e_max - e_min | phi_iso (deg) | e target | e reached | Dr reached |\n|---|";
    for (size_t a = 0; a < axes.size(); ++a) md += "---|";
    md += "---|---|---|---|---|---|---|\n";
    for (const SweepDensity& d : info.densities) {
      md += fmt::format("| {} |", d.point);
      for (const std::string& v : sweep_point_values(axes, d.point)) md += " " + v + " |";
      md += fmt::format(" {} ± {} | {} ± {} | {} | {} | {} | {} ± {} | {} |\n", g(d.e_min.mean), g(d.e_min.halfwidth95, 2),
                        g(d.e_max.mean), g(d.e_max.halfwidth95, 2), g(d.e_max.mean - d.e_min.mean, 3), g(d.phi_iso_deg, 3),
                        g(d.target_void_ratio), g(d.e_reached.mean), g(d.e_reached.halfwidth95, 2),
                        g(relative_density_of(d, d.e_reached.mean), 3));
    }
    md += "\n";
  }
  bool fouled = false;
  for (size_t p = 0; p < points; ++p) fouled = fouled || stat_of(p, "vci").stats.n > 0;
  if (fouled) {
    md += "## Achieved VCI and fines\n\n| point | vci (mean) | fines (mean) |\n|---|---|---|\n";
    for (size_t p = 0; p < points; ++p)
      md += fmt::format("| {} | {} | {} |\n", p, g(stat_of(p, "vci").stats.mean, 5), g(stat_of(p, "fines").stats.mean, 6));
  }
  write_file(dir / "report.md", md);
}

}  // namespace demcal
