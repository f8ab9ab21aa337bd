#pragma once
// A calibration problem: parameters in a normalised space u in [0, 1]^d (linear or log scale per
// parameter), the target curves, the replica seeds, the spec's [calibration] table, and the
// overrides that make one target's spec at given parameter values. Both methods (least squares in
// calibration.hpp, Bayesian in bayes.hpp) start from it.
#include <string>
#include <vector>

#include "lab_curve.hpp"
#include "replication.hpp"
#include "run_h5.hpp"
#include "spec.hpp"
#include "triaxial.hpp"

namespace demcal {

struct Parameter {
  std::string name;  // a numeric spec key, section.key
  double lower = 0, upper = 0;
  bool log_scale = false;
};
// "name:lo:hi" or "name:lo:hi:log".
Parameter parse_parameter(const std::string& flag);
double to_unit(const Parameter& p, double x);
double from_unit(const Parameter& p, double u);

enum class CalibrationMethod { not_given, bayes, least_squares };
// "bayes" or "least-squares"; SpecError "<where>: expected ..." on anything else.
CalibrationMethod parse_calibration_method(const std::string& text, const std::string& where);

// The spec's optional [calibration] table (DESIGN.md): parameters = [{name, lower, upper, scale}],
// targets = [{file, confining_pa}] (file relative to the spec's folder), method, seeds (least
// squares), replicates (bayes), budget, target_replicas; every key not given at its row's default
// (problem.cpp), parameters and targets empty. SpecError names the file and key on anything unexpected.
struct CalibrationTable {
  std::vector<Parameter> parameters;
  std::vector<LabCurve> targets;
  int seeds = 0;
  long budget = 0;
  bool budget_given = false;  // the Bayesian method caps its runs only at a budget given
  double target_replicas = 0;
  CalibrationMethod method = CalibrationMethod::not_given;
  int replicates = 0;
};
CalibrationTable load_calibration_table(const std::string& spec_path);
// One line per [calibration] key, for `demcal keys`.
std::string describe_calibration_keys();
// A key's default as the CLI help shows it ("3", "\"bayes\"").
std::string calibration_key_default(const std::string& key);

struct CalibrationProblem {
  std::string spec_path;
  std::vector<Override> overrides;   // --set values, applied before the parameters
  std::vector<Parameter> parameters;
  std::vector<LabCurve> targets;
  std::vector<uint64_t> seeds;       // the replicas of every evaluation
  // How many independent specimens (or DEM runs) each target curve is the mean of: its own packing
  // noise is the replicas' spread / sqrt(target_replicas). 1 for a single lab test.
  double target_replicas = 1;
};
// The overrides that make one triaxial target's spec at physical parameter values x: --set values,
// the parameters, the target's confining stress, and shearing a little past its last strain.
std::vector<Override> target_overrides(const CalibrationProblem& problem, const std::vector<double>& x, const LabCurve& target);
// What one target runs at physical parameter values x, with its seed: the spec at
// target_overrides, or for a direct shear target the spec without the shear_box.* overrides and the
// box's options ([shear_box] and those overrides) at the target's normal stress, sheared one curve
// step past its last displacement, with the `demcal shear-box` command that reproduces the run.
// SpecError on a bad key or value.
ReplicaTask target_task(const CalibrationProblem& problem, const std::vector<double>& x, const LabCurve& target, uint64_t seed,
                        const std::string& label);
// Linear interpolation of a curve column (kCurveColumnInfo) at each strain; the last value past the end.
double at_strain(const std::vector<CurveRow>& curve, int column, double eps);
std::vector<double> curve_at_strains(const std::vector<CurveRow>& curve, int column, const std::vector<double>& strains);
// The same for a direct shear curve: a ShearRow member at each shear displacement (m).
std::vector<double> shear_at_displacements(const std::vector<ShearRow>& curve, double ShearRow::*member,
                                           const std::vector<double>& displacements_m);

// What a stored run gives to compare with a target, at the target's points: q, eps_v and (when the
// target has it) the broken-bond fraction at its axial strains; for a direct shear target the shear
// stress and the top plate's rise (m) at its displacements, bb empty.
struct SimulatedSeries {
  std::vector<double> q, ev, bb;
};
SimulatedSeries simulated_series(const RunFile& file, const LabCurve& target);

// The text that names a problem's study (spec, overrides, parameters, every target point); each
// method adds what else changes its runs (seeds).
std::string problem_identity(const CalibrationProblem& problem);

// Checks names (numeric spec keys) and bounds by building the spec at both corners. SpecError on failure.
void check_problem(const CalibrationProblem& problem);


}  // namespace demcal
