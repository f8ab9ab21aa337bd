#pragma once
// report.md of a calibration: parameter table with standard errors and correlations, objective
// against evaluation, and each target's lab points with the best fit's replica mean and band.
// Plain data in, so that reports does not depend on the calibration layer.
#include <string>
#include <vector>

namespace demcal {

struct CalibrationTargetPlot {
  std::string file;
  double confining_pa = 0;
  std::vector<double> axial_strain, q_lab_pa;
  std::vector<std::vector<double>> q_replicas_pa;  // per replica, at the lab strains, best point
  std::vector<double> ev_lab;                      // empty when the target has no volumetric strain
  std::vector<std::vector<double>> ev_replicas;
  // A direct shear target: axial_strain holds displacements (m), q shear stress (Pa), ev the top
  // plate's rise (m), and confining_pa the normal stress.
  bool shear_box = false;
};

struct CalibrationReport {
  std::string command, spec_path, physics_id, db_path, status;
  std::string target_states_md;  // the section on targets run at their own state, or empty
  std::vector<std::string> parameter_names;
  std::vector<double> best, standard_errors;       // fit kind; NaN: not available
  std::vector<double> packing_standard_errors, interval_halfwidths;  // packing kind; 95 % interval
  // Per parameter (none: not available): the verdict's name ("identified", "not identified", "not
  // converged"), why, and the notes (Identification's parts).
  struct Verdict {
    std::string name, reasons, notes;
  };
  std::vector<Verdict> verdicts;
  std::vector<double> jacobian_steps, jacobian_noise_shares;  // per parameter (empty: not available)
  int replicas = 0;
  double target_replicas = 1;
  std::vector<std::vector<double>> correlation;
  std::string uncertainty_note;
  double objective = 0, objective_replica_sd = 0;
  long simulations = 0;
  std::vector<double> objective_history;           // per evaluation
  std::vector<std::string> stages;                 // per evaluation
  std::vector<CalibrationTargetPlot> targets;
};

// Writes report.md, the plot data, calibration_plots.gp and the SVGs into dir; returns the plots.
std::vector<std::string> write_calibration_report(const std::string& dir, const CalibrationReport& report);

}  // namespace demcal
