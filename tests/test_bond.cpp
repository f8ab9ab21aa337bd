// Parallel bonds (engine/contact_bond.hpp): elastic increments, and breakage exactly where the
// rim stress reaches the strength, in tension, bending and shear; below it, never.
#include <gtest/gtest.h>

#include <cmath>

#include "contact_bond.hpp"

using namespace demcal;

namespace {
BondLaw law() {
  BondLaw l;
  l.normal_stiffness_pa_m = 1e10;
  l.shear_stiffness_pa_m = 4e9;
  l.normal_strength_pa = 5e6;
  l.shear_strength_pa = 8e6;
  l.radius_factor = 0.5;
  return l;
}
constexpr double kR = 0.01, kDt = 1e-6;
const Vec3 kN{0, 0, 1};
}  // namespace

// Opening at constant speed: Fn = kn A v t, and the bond breaks in the first step whose stress
// reaches the strength, not before.
TEST(Bond, BreaksInTensionAtItsStrength) {
  const BondLaw l = law();
  const BondGeometry g = bond_geometry(l, kR, kR);
  EXPECT_NEAR(g.radius_m, 0.005, 1e-15);
  const double v = 1e-3;  // m/s
  BondState b;
  long k = 0;
  double last_stress = 0;
  double u = 0;
  while (!update_bond(l, kR, kR, kN, u += v * kDt, v * kN, {}, {}, kDt, b)) {
    ++k;
    last_stress = bond_tensile_stress(g, b);
    ASSERT_NEAR(b.normal_force_n, l.normal_stiffness_pa_m * g.area_m2 * v * kDt * k, 1e-9 * b.normal_force_n);
    ASSERT_LT(k, 10000000);
  }
  const long expected = static_cast<long>(std::ceil(l.normal_strength_pa / (l.normal_stiffness_pa_m * v * kDt))) - 1;
  EXPECT_NEAR(static_cast<double>(k), static_cast<double>(expected), 1.0);
  EXPECT_LT(last_stress, l.normal_strength_pa);
  EXPECT_GT(last_stress, l.normal_strength_pa * (1 - 1e-3));
  EXPECT_TRUE(b.broken);
  EXPECT_EQ(b.normal_force_n, 0.0);
  // A broken bond carries nothing, whatever happens next.
  EXPECT_FALSE(update_bond(l, kR, kR, kN, 0.0, -1.0 * kN, {}, {}, kDt, b));
  EXPECT_EQ(b.normal_force_n, 0.0);
}

// Loaded back and forth to 90 % of its strength for many cycles, it never breaks, and it is elastic:
// back where it started, it carries no force.
TEST(Bond, BelowItsStrengthNeverBreaks) {
  const BondLaw l = law();
  const BondGeometry g = bond_geometry(l, kR, kR);
  const double v = 1e-3;
  const long half = static_cast<long>(0.9 * l.normal_strength_pa / (l.normal_stiffness_pa_m * v * kDt));
  BondState b;
  double u = 0;
  for (int cycle = 0; cycle < 20; ++cycle) {
    for (long k = 0; k < half; ++k) ASSERT_FALSE(update_bond(l, kR, kR, kN, u += v * kDt, v * kN, {}, {}, kDt, b));
    for (long k = 0; k < 2 * half; ++k) ASSERT_FALSE(update_bond(l, kR, kR, kN, u -= v * kDt, -v * kN, {}, {}, kDt, b));
    for (long k = 0; k < half; ++k) ASSERT_FALSE(update_bond(l, kR, kR, kN, u += v * kDt, v * kN, {}, {}, kDt, b));
  }
  EXPECT_NEAR(b.normal_force_n, 0.0, 1e-9 * l.normal_strength_pa * g.area_m2);
  EXPECT_FALSE(b.broken);
}

// Relative rotation about an axis in the bond's plane: the bending moment kn I theta reaches the
// tensile strength on the rim at theta = sigma_c / (kn Rb), with no normal force.
TEST(Bond, BreaksInBendingAtItsStrength) {
  const BondLaw l = law();
  const BondGeometry g = bond_geometry(l, kR, kR);
  const double w = 1e-2;  // rad/s of i about x
  BondState b;
  long k = 0;
  while (!update_bond(l, kR, kR, kN, 0.0, {}, {w, 0, 0}, {}, kDt, b)) ++k;
  const double theta_c = l.normal_strength_pa / (l.normal_stiffness_pa_m * g.radius_m);
  EXPECT_NEAR(static_cast<double>(k + 1) * w * kDt, theta_c, w * kDt);
}

// Sliding: the shear force ks A us reaches the shear strength over the area.
TEST(Bond, BreaksInShearAtItsStrength) {
  const BondLaw l = law();
  const double v = 1e-3;
  BondState b;
  long k = 0;
  while (!update_bond(l, kR, kR, kN, 0.0, {v, 0, 0}, {}, {}, kDt, b)) ++k;
  const double us_c = l.shear_strength_pa / l.shear_stiffness_pa_m;
  EXPECT_NEAR(static_cast<double>(k + 1) * v * kDt, us_c, v * kDt);
}
