#include "model_comparison_report.hpp"

#include <fmt/format.h>

#include <cmath>
#include <filesystem>

#include "run_files.hpp"
#include "study.hpp"

namespace fs = std::filesystem;

namespace demcal {

namespace {
std::string pct(double x) { return std::isfinite(x) ? fmt::format("{:.0f} %", 100 * x) : "-"; }
std::string g4(double x) { return std::isfinite(x) ? fmt::format("{:.4g}", x) : "-"; }
std::string test_label(const ComparedTest& t) {
  return fmt::format("`{}` at {:g} kPa", fs::path(t.target).parent_path().filename().string() + "/" + fs::path(t.target).filename().string(),
                     t.confining_pa / 1e3);
}

// Where a variant fails: its own fit, the summaries it misses, the held-out tests its band misses.
std::string failures(const ComparedVariant& v, double misfit_z) {
  std::vector<std::string> f;
  if (v.model_error) f.push_back(fmt::format("model error on its calibration tests (p = {:.2g})", v.fit_p));
  if (!v.converged) f.push_back("its calibration did not converge");
  if (!v.misfit_names.empty()) {
    std::string m;
    for (size_t i = 0; i < v.misfit_names.size(); ++i) m += fmt::format("{}{} (z {:+.1f})", i ? ", " : "", v.misfit_names[i], v.misfit_z[i]);
    f.push_back(fmt::format("summaries beyond {:g} standard deviations at the MAP: {}", misfit_z, m));
  }
  std::string missed_q, missed_ev;
  int nq = 0, nev = 0;
  for (const ComparedTest& t : v.tests) {
    if (t.q_coverage < 0.5) missed_q += fmt::format("{}{} ({}, q_peak {:+.0f} %)", nq++ ? ", " : "", test_label(t), pct(t.q_coverage), 100 * t.q_peak_error);
    if (std::isfinite(t.ev_coverage) && t.ev_coverage < 0.5)
      missed_ev += fmt::format("{}{} ({}, end eps_v {:+.2f} %)", nev++ ? ", " : "", test_label(t), pct(t.ev_coverage), 100 * t.ev_end_error);
  }
  if (nq) f.push_back(fmt::format("the 90 % band holds fewer than half the q points of {} of {} held-out tests: {}", nq, v.tests.size(), missed_q));
  if (nev)
    f.push_back(fmt::format("the 90 % band holds fewer than half the eps_v points of {} of {} held-out tests: {}", nev, v.tests.size(), missed_ev));
  if (f.empty()) return "nowhere these checks look";
  std::string s;
  for (const std::string& x : f) s += "\n  - " + x;
  return s;
}
}  // namespace

void write_model_comparison_report(const std::string& dir_s, const ModelComparisonReport& r) {
  const fs::path dir(dir_s);
  std::string csv = "rank,variant,mean_rank,q_interval_score,ev_interval_score,q_band_coverage,ev_band_coverage,fit_p,model_error,converged,"
                    "misfit_summaries,dem_runs,calibration,prediction\n";
  std::string held = "variant,target,confining_pa,points,q_band_coverage,ev_band_coverage,q_interval_score,ev_interval_score,q_peak_error,ev_end_error\n";
  for (const ComparedVariant& v : r.variants) {
    csv += fmt::format("{},{},{},{},{},{},{},{},{},{},{},{},{},{}\n", v.rank, csv_field(v.name), csv_number(v.mean_rank), csv_number(v.q_score),
                       csv_number(v.ev_score), csv_number(v.q_coverage), csv_number(v.ev_coverage), csv_number(v.fit_p), v.model_error,
                       v.converged, v.misfit_names.size(), v.dem_runs, csv_field(v.calibration_dir), csv_field(v.prediction_dir));
    for (const ComparedTest& t : v.tests)
      held += fmt::format("{},{},{},{},{},{},{},{},{},{}\n", csv_field(v.name), csv_field(t.target), csv_number(t.confining_pa), t.points,
                          csv_number(t.q_coverage), csv_number(t.ev_coverage), csv_number(t.q_score), csv_number(t.ev_score),
                          csv_number(t.q_peak_error), csv_number(t.ev_end_error));
  }
  write_text_atomically((dir / "comparison.csv").string(), csv);
  write_text_atomically((dir / "held_out.csv").string(), held);

  const ComparedVariant& best = r.variants.front();
  const size_t tests = best.tests.size();
  bool all_error = true;
  for (const ComparedVariant& v : r.variants) all_error = all_error && v.model_error;
  std::string md = "# Model comparison\n\n";
  md += fmt::format("Reproduce: `{}`\n\n", r.command);
  md += fmt::format(
      "Each variant was calibrated on the same tests and predicted on the same {} held-out tests. Scores are on the held-out "
      "tests only: the 90 % band's coverage of the measured points, and its interval score (the band's width plus 20 times the "
      "distance by which a point falls outside it; lower is better; q's divided by the test's measured q_peak, eps_v's in "
      "strain), averaged over the tests. The ranking is the mean of a variant's two ranks (q's score, eps_v's), ties by q's.\n\n",
      tests);
  md += fmt::format("**The held-out tests prefer `{}`** (interval score {} in q, {} in eps_v; its band holds {} of the q points and {} of "
                    "the eps_v points).{}\n\n",
                    best.name, g4(best.q_score), g4(best.ev_score), pct(best.q_coverage), pct(best.ev_coverage),
                    all_error ? " No variant fits its own calibration tests (every one ends at model error): the ranking says "
                                "which fails least, not that one is right."
                              : best.model_error ? " But it does not fit its own calibration tests (model error), so its "
                                                   "predictions are the nearest fit of a wrong model."
                                                 : "");
  md += "| rank | variant | q interval score | eps_v interval score | q points in band | eps_v points in band | fit p (calibration) | "
        "converged | summaries beyond 3 sd | DEM runs |\n|---|---|---|---|---|---|---|---|---|---|\n";
  for (const ComparedVariant& v : r.variants)
    md += fmt::format("| {} | `{}` | {} | {} | {} | {} | {:.2g}{} | {} | {} | {} |\n", v.rank, v.name, g4(v.q_score), g4(v.ev_score),
                      pct(v.q_coverage), pct(v.ev_coverage), v.fit_p, v.model_error ? " (model error)" : "", v.converged ? "yes" : "no",
                      v.misfit_names.size(), v.dem_runs);
  md += "\n## Where each variant fails\n\n";
  for (const ComparedVariant& v : r.variants)
    md += fmt::format("- `{}` (calibration `{}`, prediction `{}`): {}\n", v.name, v.calibration_dir, v.prediction_dir, failures(v, r.misfit_z));
  md += "\n## Per held-out test\n\n| test |";
  for (const ComparedVariant& v : r.variants) md += fmt::format(" `{}` q_peak error, end eps_v error (%), q / eps_v in band |", v.name);
  md += "\n|---|";
  for (size_t i = 0; i < r.variants.size(); ++i) md += "---|";
  md += "\n";
  for (size_t t = 0; t < tests; ++t) {
    md += "| " + test_label(best.tests[t]) + " |";
    for (const ComparedVariant& v : r.variants) {
      const ComparedTest& x = v.tests[t];
      md += fmt::format(" {:+.0f} %, {:+.2f}, {} / {} |", 100 * x.q_peak_error, 100 * x.ev_end_error, pct(x.q_coverage), pct(x.ev_coverage));
    }
    md += "\n";
  }
  md += "\nTables: comparison.csv (per variant), held_out.csv (per variant and test).\n";
  write_text_atomically((dir / "report.md").string(), md);
}

}  // namespace demcal
