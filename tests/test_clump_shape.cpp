// Clump templates: mass properties of the union of spheres against analytic values (one sphere,
// two overlapping spheres: the lens is counted once) and against a much finer grid.
#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

#include "clump_shape.hpp"

using namespace demcal;

TEST(ClumpShape, OneSphereHasTheSphereVolumeAndInertia) {
  const double r = 0.02;
  const ClumpMassProperties p = union_mass_properties({"one", {{0.1, -0.2, 0.3}}, {r}});
  const double v = 4.0 / 3.0 * M_PI * r * r * r;
  EXPECT_NEAR(p.volume_m3, v, 2e-3 * v);
  EXPECT_LE(std::abs(p.volume_m3 - v), 4 * p.volume_error_m3) << "the stated error does not cover the true one";
  EXPECT_NEAR(p.centroid_m.x, 0.1, 1e-3 * r);  // shifted grids break the symmetry by a sliver of a cell
  EXPECT_NEAR(p.centroid_m.y, -0.2, 1e-3 * r);
  EXPECT_NEAR(p.centroid_m.z, 0.3, 1e-3 * r);
  for (double i : p.principal_inertia_m5) EXPECT_NEAR(i, 0.4 * v * r * r, 5e-3 * 0.4 * v * r * r);
}

// Two spheres of radius r, centres d apart: union = 2 V - lens, lens = pi (4r + d)(2r - d)^2 / 12.
TEST(ClumpShape, OverlapIsCountedOnce) {
  const double r = 0.01, d = 0.012;
  const ClumpTemplate t{"pair", {{0, 0, 0}, {d, 0, 0}}, {r, r}};
  const ClumpMassProperties p = union_mass_properties(t);
  const double v = 4.0 / 3.0 * M_PI * r * r * r, lens = M_PI * (4 * r + d) * (2 * r - d) * (2 * r - d) / 12.0;
  EXPECT_NEAR(p.sum_of_spheres_m3, 2 * v, 1e-18);
  EXPECT_NEAR(p.volume_m3, 2 * v - lens, 2e-3 * (2 * v - lens));
  EXPECT_LE(std::abs(p.volume_m3 - (2 * v - lens)), 4 * p.volume_error_m3);
  EXPECT_NEAR(p.centroid_m.x, 0.5 * d, 1e-3 * r);
  EXPECT_NEAR(p.centroid_m.y, 0.0, 1e-3 * r);
  // Prolate along x: the smallest principal moment is about x, the other two are equal.
  EXPECT_NEAR(std::abs(p.principal_axes[0].x), 1.0, 1e-6);
  EXPECT_LT(p.principal_inertia_m5[0], p.principal_inertia_m5[1]);
  EXPECT_NEAR(p.principal_inertia_m5[1], p.principal_inertia_m5[2], 2e-3 * p.principal_inertia_m5[2]);
  // The moment about the axis is below that of two whole spheres (the lens is near the axis).
  EXPECT_LT(p.principal_inertia_m5[0], 2 * 0.4 * v * r * r);
}

// Against a grid four times finer, the default result is within four of its standard errors.
TEST(ClumpShape, StatedErrorCoversAFinerGrid) {
  const ClumpTemplate t{"tetra", {{0, 0, 0}, {0.01, 0, 0}, {0.005, 0.0087, 0}, {0.005, 0.0029, 0.0082}}, {0.006, 0.005, 0.006, 0.0055}};
  const ClumpMassProperties p = union_mass_properties(t), fine = union_mass_properties(t, 240, 8);
  EXPECT_GT(p.volume_error_m3, 0.0);
  EXPECT_LE(std::abs(p.volume_m3 - fine.volume_m3), 4 * std::hypot(p.volume_error_m3, fine.volume_error_m3));
  for (int a = 0; a < 3; ++a)
    EXPECT_LE(std::abs(p.principal_inertia_m5[a] - fine.principal_inertia_m5[a]),
              4 * std::hypot(p.inertia_error_m5[a], fine.inertia_error_m5[a]));
  EXPECT_LT(p.volume_m3, p.sum_of_spheres_m3);
}

TEST(ClumpShape, BadTemplatesAreRefused) {
  EXPECT_THROW(union_mass_properties({"empty", {}, {}}), std::invalid_argument);
  EXPECT_THROW(union_mass_properties({"negative", {{0, 0, 0}}, {-1.0}}), std::invalid_argument);
}
