#pragma once
// report.md of `demcal predict`: where the draws came from, the density the spec was brought to
// (when it names a relative density), the runs, and per target the predictive band's coverage of
// the measured q and eps_v points, with a plot over each curve and the command that reproduces it.
#include <string>
#include <vector>

#include "bayes_report.hpp"

namespace demcal {

struct PredictionDensity {  // the spec's triaxial.relative_density, resolved
  double relative_density = 0, e_min = 0, e_max = 0, target_void_ratio = 0, phi_iso_deg = 0, e_reached = 0;
};

struct EmulatedSummaryRow {  // the emulators' 90 % interval of one summary at a target's conditions
  std::string name;
  double lab = 0, q05 = 0, q50 = 0, q95 = 0;
  int dem_runs = 0, dem_inside = 0;  // DEM check runs, and of them inside the interval
};
struct EmulatedTargetRow {
  std::string file, conditions;  // conditions: as the report prints them
  bool extrapolated = false;
  std::vector<EmulatedSummaryRow> summaries;
};

struct PredictionReport {
  std::string command, spec_path, physics_id, db_path, posterior_path;
  std::string target_states_md;  // the section on targets run at their own state, or empty
  std::vector<std::string> parameter_names;
  std::vector<std::vector<double>> draws;   // per run, physical values
  std::vector<std::string> draw_status;     // per run: "ok" or why it failed
  bool has_density = false;
  PredictionDensity density;
  long simulated = 0, cached = 0;
  std::vector<BayesBandPlot> bands;
  std::string emulator_path;                // a calibration over conditions' emulators.json, or empty
  std::vector<EmulatedTargetRow> emulated;  // per target, when emulator_path is set
};

// Writes report.md, the band plots' data, prediction_plots.gp and the SVGs into dir.
std::vector<std::string> write_prediction_report(const std::string& dir, const PredictionReport& report);

}  // namespace demcal
