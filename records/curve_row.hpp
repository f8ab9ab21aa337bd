#pragma once
// One row of a triaxial run's curve. Each X(name, unit, meaning) row of DEMCAL_CURVE_COLUMNS
// declares a CurveRow member, its column index col_<name> and its entry in kCurveColumnInfo, in
// curve.csv's and run.h5 /curve's order; the writers, the readers and `demcal fields` read them.
// Adding a column is one row here plus the line of the test that fills it.

namespace demcal {

#define DEMCAL_CURVE_COLUMNS(X)                                                                                          \
  X(axial_strain, "1", "engineering axial strain since shearing began, compression positive")                           \
  X(volumetric_strain, "1", "the cell's volume change since shearing began over its volume, compression positive")      \
  X(sigma1_pa, "Pa", "axial stress: the mean of the two axial walls'")                                                  \
  X(sigma3_pa, "Pa", "lateral stress: the mean of the four lateral walls'")                                             \
  X(q_pa, "Pa", "deviator stress sigma1 - sigma3")                                                                     \
  X(p_pa, "Pa", "mean stress (sigma1 + 2 sigma3)/3")                                                                   \
  X(phi_mob_deg, "deg", "mobilised friction angle asin((sigma1 - sigma3)/(sigma1 + sigma3))")                           \
  X(void_ratio, "1", "the cell's volume less the solids', over the solids'")                                            \
  X(coordination, "1", "particle-particle contacts per particle, 2 Nc / N (walls not counted)")                         \
  X(unbalanced_ratio, "1", "mean resultant force on a particle over the mean contact force (YADE's unbalancedForce)")   \
  X(broken_bond_fraction, "1", "asperity bonds broken since the sample was made (0 without asperities)")

struct CurveRow {
#define DEMCAL_CURVE_MEMBER(name, unit, meaning) double name;
  DEMCAL_CURVE_COLUMNS(DEMCAL_CURVE_MEMBER)
#undef DEMCAL_CURVE_MEMBER
};

enum CurveColumn : int {
#define DEMCAL_CURVE_INDEX(name, unit, meaning) col_##name,
  DEMCAL_CURVE_COLUMNS(DEMCAL_CURVE_INDEX)
#undef DEMCAL_CURVE_INDEX
  kCurveColumnCount
};

struct CurveColumnInfo {
  const char* name;
  double CurveRow::*member;  // a member-pointer table, not pointer arithmetic over the struct
  const char* unit;
  const char* meaning;
};
inline constexpr CurveColumnInfo kCurveColumnInfo[kCurveColumnCount] = {
#define DEMCAL_CURVE_INFO(name, unit, meaning) {#name, &CurveRow::name, unit, meaning},
    DEMCAL_CURVE_COLUMNS(DEMCAL_CURVE_INFO)
#undef DEMCAL_CURVE_INFO
};

// The name of column c.
inline const char* curve_column_name(int c) { return kCurveColumnInfo[c].name; }
// Column c of a row, in the order of kCurveColumnInfo.
inline double curve_value(const CurveRow& r, int c) { return r.*kCurveColumnInfo[c].member; }
inline double& curve_value(CurveRow& r, int c) { return r.*kCurveColumnInfo[c].member; }

}  // namespace demcal
