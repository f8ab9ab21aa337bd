#pragma once
// The summaries of one run: its run scalars and summary.json (names and keys fixed by DESIGN.md);
// curve.csv and the atomic write are records/run_files.hpp.
#include <string>
#include <utility>
#include <vector>

#include "curve_metrics.hpp"
#include "run_files.hpp"
#include "run_scalars.hpp"
#include "shear_box.hpp"
#include "triaxial.hpp"

namespace demcal {

// The run scalars (run_scalars.hpp) of a result: NaN, and fit_status "not fitted", for a failed run.
RunScalars run_scalars(const TriaxialResult& result, const CurveMetrics& metrics);
std::string summary_json(const TriaxialResult& result, const CurveMetrics& metrics, uint64_t seed);
// A direct shear run's summary.json (`demcal shear-box`, and a calibration's shear targets), which
// records the command that reproduces the run.
std::string shear_summary_json(const ShearBoxResult& result, const ShearBoxOptions& options, uint64_t seed,
                               const std::string& command);
// One line per run scalar (name, unit, study, meaning), per curve column and per shear-box column
// and metric: `demcal fields`.
std::string describe_run_outputs();

}  // namespace demcal
