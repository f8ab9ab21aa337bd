#pragma once
// report.md, comparison.csv and held_out.csv of `demcal compare-models`: the variants ranked by
// their held-out scores, each one's fit check and where it fails. Plain data in, so that reports
// does not depend on the calibration layer.
#include <string>
#include <vector>

namespace demcal {

struct ComparedTest {
  std::string target;
  double confining_pa = 0;
  int points = 0;
  double q_coverage = 0, ev_coverage = 0, q_score = 0, ev_score = 0, q_peak_error = 0, ev_end_error = 0;
};

struct ComparedVariant {
  std::string name, calibration_dir, prediction_dir;
  int rank = 0;
  double mean_rank = 0;
  double fit_p = 1;
  bool model_error = false, converged = false;
  long dem_runs = 0;
  std::vector<std::string> misfit_names;  // summaries beyond misfit_z at the MAP
  std::vector<double> misfit_z;
  double q_coverage = 0, ev_coverage = 0, q_score = 0, ev_score = 0;
  std::vector<ComparedTest> tests;
};

struct ModelComparisonReport {
  std::string command;
  double misfit_z = 3;
  std::vector<ComparedVariant> variants;  // best first
};

// Writes report.md, comparison.csv and held_out.csv into dir.
void write_model_comparison_report(const std::string& dir, const ModelComparisonReport& report);

}  // namespace demcal
