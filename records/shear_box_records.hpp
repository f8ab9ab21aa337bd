#pragma once
// The records of a direct shear run, declared as the triaxial curve is (curve_row.hpp): each
// X(name, unit, meaning) row of DEMCAL_SHEAR_COLUMNS is a ShearRow member (shear_curve.csv, run.h5
// /shear_box, in that order) and each of DEMCAL_SHEAR_METRICS a ShearBoxMetrics member
// (summary.json); `demcal fields` lists both. A row's stresses are means over the steps since the
// previous row (one step for the first); its displacements are the row's own.
#include <string>
#include <utility>
#include <vector>

namespace demcal {

#define DEMCAL_SHEAR_COLUMNS(X)                                                                                          \
  X(shear_displacement_m, "m", "displacement of the upper half since shearing began")                                   \
  X(shear_strain, "1", "shear displacement over the box length")                                                        \
  X(shear_stress_pa, "Pa", "force the lower half's sides take over the nominal area L W: what crosses the shear plane") \
  X(shear_stress_corrected_pa, "Pa", "the same force over the contact area of the halves, W (L - displacement)")        \
  X(drive_shear_stress_pa, "Pa",                                                                                        \
    "force that drives the upper half over L W: exceeds shear_stress_pa by the local damping's drag on the grains "     \
    "that move with the upper half")                                                                                    \
  X(normal_stress_pa, "Pa", "normal stress on the top plate")                                                           \
  X(vertical_displacement_m, "m", "the top plate's rise since shearing began (dilation positive)")                      \
  X(stress_ratio, "1", "shear_stress_pa over normal_stress_pa")                                                         \
  X(phi_mob_deg, "deg", "mobilised friction angle atan(shear stress / normal stress)")                                  \
  X(coordination, "1", "particle-particle contacts per particle, 2 Nc / N (walls not counted)")                         \
  X(unbalanced_ratio, "1", "mean resultant force on a particle over the mean contact force (YADE's unbalancedForce)")

struct ShearRow {
#define DEMCAL_SHEAR_MEMBER(name, unit, meaning) double name;
  DEMCAL_SHEAR_COLUMNS(DEMCAL_SHEAR_MEMBER)
#undef DEMCAL_SHEAR_MEMBER
};

struct ShearColumnInfo {
  const char* name;
  double ShearRow::*member;
  const char* unit;
  const char* meaning;
};
inline constexpr ShearColumnInfo kShearColumnInfo[] = {
#define DEMCAL_SHEAR_INFO(name, unit, meaning) {#name, &ShearRow::name, unit, meaning},
    DEMCAL_SHEAR_COLUMNS(DEMCAL_SHEAR_INFO)
#undef DEMCAL_SHEAR_INFO
};
inline constexpr int kShearColumnCount = static_cast<int>(sizeof(kShearColumnInfo) / sizeof(kShearColumnInfo[0]));

// What the curve says (experiments/shear_box.cpp, shear_box_metrics).
#define DEMCAL_SHEAR_METRICS(X)                                                                                          \
  X(tau_peak_pa, "Pa", "peak shear stress")                                                                             \
  X(shear_strain_at_peak, "1", "shear strain at the peak")                                                              \
  X(phi_peak_deg, "deg", "peak friction angle atan(tau_peak / sigma_n)")                                                \
  X(tau_residual_pa, "Pa", "residual shear stress: the mean over the rows in the last 20 % of the displacement")        \
  X(phi_residual_deg, "deg", "residual friction angle atan(tau_residual / sigma_n)")                                    \
  X(max_dilation_m, "m", "the top plate's highest rise")                                                                \
  X(final_vertical_displacement_m, "m", "the top plate's rise at the end")                                              \
  X(dilation_angle_deg, "deg", "steepest atan(d dz / d dx), a least-squares slope over 5 rows")                         \
  X(normal_stress_max_deviation, "1", "largest |sigma_n - target| / target over the rows")

struct ShearBoxMetrics {
#define DEMCAL_SHEAR_METRIC_MEMBER(name, unit, meaning) double name = 0;
  DEMCAL_SHEAR_METRICS(DEMCAL_SHEAR_METRIC_MEMBER)
#undef DEMCAL_SHEAR_METRIC_MEMBER
};

struct ShearMetricInfo {
  const char* name;
  double ShearBoxMetrics::*member;
  const char* unit;
  const char* meaning;
};
inline constexpr ShearMetricInfo kShearMetricInfo[] = {
#define DEMCAL_SHEAR_METRIC_INFO(name, unit, meaning) {#name, &ShearBoxMetrics::name, unit, meaning},
    DEMCAL_SHEAR_METRICS(DEMCAL_SHEAR_METRIC_INFO)
#undef DEMCAL_SHEAR_METRIC_INFO
};

// The curve as named columns (run.h5 /shear_box) and back; shear_rows throws std::runtime_error
// naming a missing column or one of another length.
using ShearColumns = std::vector<std::pair<std::string, std::vector<double>>>;
ShearColumns shear_columns(const std::vector<ShearRow>& curve);
std::vector<ShearRow> shear_rows(const ShearColumns& columns);

}  // namespace demcal
