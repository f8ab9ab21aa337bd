#pragma once
// Clump templates on disk: a CSV with columns x_m, y_m, z_m, radius_m (one sphere per row, '#'
// comments), or the name of a template shipped in experiments/shapes/ (NAME.csv there).
#include <string>

#include "clump_shape.hpp"
#include "spec.hpp"  // SpecError

namespace demcal {

// SpecError names the file and line on a missing column, a non-numeric cell, a radius <= 0, no rows.
ClumpTemplate read_clump_template(const std::string& path);
// path if it is a file, else shapes_dir/NAME.csv; SpecError listing what was tried when neither exists.
ClumpTemplate find_clump_template(const std::string& name_or_path, const std::string& shapes_dir);

}  // namespace demcal
