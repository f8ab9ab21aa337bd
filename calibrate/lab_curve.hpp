#pragma once
// A laboratory target curve (DESIGN.md, interface contract): a CSV with a header row naming at
// least `axial_strain` (fraction) and `q_pa`, optionally `volumetric_strain` (fraction, compression
// positive) and `broken_bond_fraction`; '#' lines are comments. The confining stress comes from the spec or FILE@CONFINING_PA.
// A direct shear target (`demcal shear-box`) names `shear_displacement_m` and `shear_stress_pa`
// instead, optionally `vertical_displacement_m` (dilation positive), and its @ value is the normal
// stress: the same three series fill the same members, with the meanings below.
// Every problem raises SpecError naming the file and line: a missing column, a non-numeric cell, a
// row of the wrong length, strain that does not increase, an empty file.
#include <cmath>
#include <string>
#include <vector>

#include "spec.hpp"

namespace demcal {

struct LabCurve {
  std::string path;
  bool shear_box = false;                 // a direct shear target: the three series below are
                                          // shear_displacement_m, shear_stress_pa, vertical_displacement_m
  double confining_pa = 0;                // the shear box's normal stress
  std::vector<double> axial_strain;
  std::vector<double> q_pa;
  std::vector<double> volumetric_strain;  // empty when the file has none
  // Optional column broken_bond_fraction (asperity breakage, e.g. McDowell & Li's Fig. 7c/f as a
  // fraction); empty when the file has none.
  std::vector<double> broken_bond_fraction;
  // The test's own state at the start of shearing, when the lab gives it (at most one of the two
  // >= 0): its void ratio, or its relative density (a fraction). The calibration brings each such
  // target's runs to it by their compaction friction (resolved_compaction_friction_deg, found
  // before any run; NaN until then or without a state).
  double void_ratio = -1;
  double relative_density = -1;
  double resolved_compaction_friction_deg = NAN;
  bool has_state() const { return void_ratio >= 0 || relative_density >= 0; }
};

LabCurve read_lab_curve(const std::string& path, double confining_pa);
// "FILE@CONFINING_PA", e.g. "lab_50kpa.csv@50e3" (a shear target: FILE@NORMAL_STRESS_PA), and
// optionally its state: "FILE@CONFINING_PA@e0=0.545" or "FILE@CONFINING_PA@relative_density=0.8".
LabCurve read_lab_target(const std::string& target);
// Sets a target's state from "e0=0.545" or "relative_density=0.8"; SpecError (naming where) otherwise.
void set_target_state(LabCurve& target, const std::string& state, const std::string& where);

}  // namespace demcal
