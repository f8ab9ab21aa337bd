#pragma once
// report.md of a Bayesian calibration (`demcal calibrate --method bayes`): the posterior table with
// its diagnostics and verdicts, the checks (model error, emulator, convergence), the summaries, the
// Sobol indices, and plots (corner, predictive bands over each lab curve, Sobol bars), each with the
// command that redraws it. Plain data in, so that reports does not depend on the calibration layer.
#include <string>
#include <vector>

namespace demcal {

struct BayesParameterRow {
  std::string name;
  double lower = 0, upper = 0;
  bool log_scale = false;
  double mean = 0, sd = 0, q05 = 0, q50 = 0, q95 = 0, map = 0, rhat = 0, ess = 0;
  std::string identification;
};

struct BayesSummaryRow {
  std::string name;
  double observed = 0, emulated_at_map = 0, emulator_sd = 0, noise_sd = 0;
};

struct BayesSobolRow {
  std::string output, parameter, domain;
  double s1 = 0, s1_low = 0, s1_high = 0, st = 0, st_low = 0, st_high = 0;
};

struct BayesBandPlot {
  std::string file;
  double confining_pa = 0;
  std::vector<double> axial_strain, q_lab_pa, q05, q50, q95;
  std::vector<double> ev_lab, ev05, ev50, ev95;  // ev_lab empty: the target has no volumetric strain
  double q_coverage = 0, ev_coverage = 0;
  int runs = 0;
  bool shear_box = false;  // a direct shear target: shear displacement, shear stress, vertical displacement (m, Pa, m)
};

struct BayesReport {
  std::string command, spec_path, physics_id, db_path, stop_reason;
  std::string target_states_md;  // the section on targets run at their own state, or empty
  std::string blas;  // the library file of the BLAS the emulators were fitted with
  std::vector<BayesParameterRow> parameters;
  std::vector<BayesSummaryRow> summaries;
  std::string conditions_md;   // the paragraph on control inputs (bayes_dem.hpp), or empty
  std::string summaries_note;  // how the emulated values were made comparable with the lab's, or empty
  long dem_runs = 0, simulations = 0, predictive_simulations = 0, failed_runs = 0;
  int posterior_replicates = 0;  // replicates at the first posterior's median, which then measured the noise (0: none)
  int replicates = 0, replicates_ok = 0, initial_runs = 0, adaptive_rounds = 0, chains = 0, draws_per_chain = 0;
  double loo_fraction_within_3 = 0, max_variance_ratio_hpd = 0, fit_p = 1;
  bool model_error = false;
  std::vector<BayesSobolRow> sobol;
  std::vector<BayesBandPlot> bands;
};

// Band plots over each lab curve (q, and eps_v when the target has it): predictive_<t>.dat and a
// gnuplot block per plot appended to script; runs_at says where the runs were ("posterior draws").
// Targets without runs get none. Returns the SVG names.
std::vector<std::string> band_plots(const std::string& dir, const std::vector<BayesBandPlot>& bands, const std::string& runs_at,
                                    std::string& script);

// Writes report.md, the plot data, bayes_plots.gp and the SVGs into dir (posterior_samples.csv must
// be there already: the corner plot reads it); returns the plots.
std::vector<std::string> write_bayes_report(const std::string& dir, const BayesReport& report);

}  // namespace demcal
