#pragma once
// The run scalars: the one list of what a run reports as numbers (MuJoCo's mjxmacro.h is the
// model). Each X(name, unit, study, meaning) row declares a RunScalars member and drives every
// writer and reader: the runs table of the registry (columns, inserts, selects, and the column an
// older database gains on opening), runs.csv, summary.json, run.h5's /scalars, the quantities that
// replicate and cov-study summarise (study = true) and `demcal fields`. Adding a quantity is one row
// here plus the line that computes it (uq/run_outputs.cpp, run_scalars()).
#include <cmath>
#include <string>

namespace demcal {

#define DEMCAL_RUN_SCALARS(X)                                                                                   \
  X(e0, "-", true, "void ratio at the end of isotropic compression")                                           \
  X(q_peak_pa, "Pa", true, "peak deviator stress q = s1 - s3")                                                  \
  X(axial_strain_at_peak, "-", false, "axial strain at the peak")                                               \
  X(phi_peak_deg, "deg", true, "peak mobilised friction angle asin((s1 - s3)/(s1 + s3))")                       \
  X(E0_pa, "Pa", true, "initial tangent modulus of the hyperbolic fit q = eps/(1/E0 + eps/q_ult)")            \
  X(q_ult_pa, "Pa", true, "asymptotic deviator stress of the hyperbolic fit")                                   \
  X(E50_pa, "Pa", true, "secant modulus at half the peak deviator stress")                                      \
  X(fit_rmse_pa, "Pa", false, "root-mean-square residual of the hyperbolic fit")                               \
  X(vci, "-", false, "fouling: void contaminant index achieved, fines' volume at fouling.porosity over the skeleton's voids (empty: clean)") \
  X(fines, "-", false, "fouling: fine spheres inserted before shearing (empty: clean)")

struct RunScalars {
#define DEMCAL_DECLARE_SCALAR(name, unit, study, meaning) double name = NAN;
  DEMCAL_RUN_SCALARS(DEMCAL_DECLARE_SCALAR)
#undef DEMCAL_DECLARE_SCALAR
  std::string fit_status;  // "ok", "failed: <reason>" or "not fitted"; written after the numbers
};

struct RunScalarField {
  const char* name;
  const char* unit;
  bool study;  // summarised by replicate and cov-study
  const char* meaning;
  double RunScalars::*member;
};

inline constexpr RunScalarField kRunScalarFields[] = {
#define DEMCAL_SCALAR_ROW(name, unit, study, meaning) {#name, unit, study, meaning, &RunScalars::name},
    DEMCAL_RUN_SCALARS(DEMCAL_SCALAR_ROW)
#undef DEMCAL_SCALAR_ROW
};

// The field of that name, or null.
inline const RunScalarField* find_run_scalar(const std::string& name) {
  for (const RunScalarField& f : kRunScalarFields)
    if (name == f.name) return &f;
  return nullptr;
}

}  // namespace demcal
