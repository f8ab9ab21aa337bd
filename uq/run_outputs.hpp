#pragma once
// The files of one run: curve.csv and summary.json (names and keys fixed by DESIGN.md).
#include <string>

#include "curve_metrics.hpp"
#include "run_scalars.hpp"
#include "triaxial.hpp"

namespace demcal {

// Doubles are written with 17 significant digits so that files compare bit for bit.
void write_curve_csv(const std::string& path, const std::vector<CurveRow>& curve);
// The run scalars (run_scalars.hpp) of a result: NaN, and fit_status "not fitted", for a failed run.
RunScalars run_scalars(const TriaxialResult& result, const CurveMetrics& metrics);
std::string summary_json(const TriaxialResult& result, const CurveMetrics& metrics, uint64_t seed);
// One line per run scalar (name, unit, study, meaning) and per curve column: `demcal fields`.
std::string describe_run_outputs();
// Writes to path.tmp, then renames: a reader never sees half a file.
void write_text_atomically(const std::string& path, const std::string& text);

}  // namespace demcal
