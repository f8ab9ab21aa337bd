#pragma once
// Outputs of `demcal shear-box`: shear_curve.csv (one row per curve step, kShearColumnInfo), summary.json
// (the box, the consolidated sample, peak and residual strength, dilation, timing), run.h5's
// /shear_box columns, and shear.svg (shear stress and vertical displacement against displacement)
// drawn by shear.gp with the command that reproduces the run.
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "shear_box.hpp"

namespace demcal {

// Writes shear_curve.csv (when the run has a curve), summary.json and, with plot, shear.gp and shear.svg.
void write_shear_box_outputs(const std::string& dir, const std::vector<ShearRow>& curve, const std::string& summary_json,
                             const ShearBoxOptions& options, const std::string& command, bool plot);

}  // namespace demcal
