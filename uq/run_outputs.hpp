#pragma once
// The files of one run: curve.csv and summary.json (names and keys fixed by DESIGN.md).
#include <string>

#include "curve_metrics.hpp"
#include "triaxial.hpp"

namespace demcal {

// Doubles are written with 17 significant digits so that files compare bit for bit.
void write_curve_csv(const std::string& path, const std::vector<CurveRow>& curve);
std::string summary_json(const TriaxialResult& result, const CurveMetrics& metrics, uint64_t seed);
// Writes to path.tmp, then renames: a reader never sees half a file.
void write_text_atomically(const std::string& path, const std::string& text);

}  // namespace demcal
