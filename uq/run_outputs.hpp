#pragma once
// The files of one run: curve.csv and summary.json (names and keys fixed by DESIGN.md).
#include <string>
#include <utility>
#include <vector>

#include "curve_metrics.hpp"
#include "run_scalars.hpp"
#include "shear_box.hpp"
#include "triaxial.hpp"

namespace demcal {

// Doubles are written with 17 significant digits so that files compare bit for bit.
void write_curve_csv(const std::string& path, const std::vector<CurveRow>& curve);
// The run scalars (run_scalars.hpp) of a result: NaN, and fit_status "not fitted", for a failed run.
RunScalars run_scalars(const TriaxialResult& result, const CurveMetrics& metrics);
std::string summary_json(const TriaxialResult& result, const CurveMetrics& metrics, uint64_t seed);
// A direct shear run (`demcal shear-box`, and a calibration's shear targets): its curve as named
// columns (run.h5 /shear_box) and back (shear_rows throws naming a missing column), and its
// summary.json, which records the command that reproduces the run.
using ShearColumns = std::vector<std::pair<std::string, std::vector<double>>>;
ShearColumns shear_columns(const std::vector<ShearRow>& curve);
std::vector<ShearRow> shear_rows(const ShearColumns& columns);
std::string shear_summary_json(const ShearBoxResult& result, const ShearBoxOptions& options, uint64_t seed,
                               const std::string& command);
// One line per run scalar (name, unit, study, meaning) and per curve column: `demcal fields`.
std::string describe_run_outputs();
// Writes to path.tmp, then renames: a reader never sees half a file.
void write_text_atomically(const std::string& path, const std::string& text);
// A lab file as a report names it: its folder and name ("dense_ID0.8/sigma3_050kPa.csv"), since
// series of one material often share file names across folders.
std::string lab_file_label(const std::string& path);

}  // namespace demcal
