#pragma once
// Writing a run's files and a study's: every file is written beside its final name and renamed over
// it, so a reader (or a process killed halfway) never leaves half a file.
#include <string>
#include <vector>

#include "curve_row.hpp"

namespace demcal {

// Writes to a temporary name beside path, then renames; throws std::runtime_error naming the file.
void write_text_atomically(const std::string& path, const std::string& text);
// curve.csv: the columns of curve_row.hpp, doubles with 17 significant digits so that files compare
// bit for bit.
void write_curve_csv(const std::string& path, const std::vector<CurveRow>& curve);
// A lab file as a report names it: its folder and name ("dense_ID0.8/sigma3_050kPa.csv"), since
// series of one material often share file names across folders.
std::string lab_file_label(const std::string& path);

}  // namespace demcal
