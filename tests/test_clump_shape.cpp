// Clump templates: mass properties of the union of spheres against analytic values (one sphere,
// two overlapping spheres: the lens is counted once) and against a much finer grid; 2-D shape
// indices; the shipped templates; template files with errors.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <stdexcept>

#include "clump_shape.hpp"
#include "clump_template.hpp"
#include "vec3.hpp"

using namespace demcal;

TEST(ClumpShape, OneSphereHasTheSphereVolumeAndInertia) {
  const double r = 0.02;
  const ClumpMassProperties p = union_mass_properties({"one", {{0.1, -0.2, 0.3}}, {r}});
  const double v = 4.0 / 3.0 * kPi * r * r * r;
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
  const double v = 4.0 / 3.0 * kPi * r * r * r, lens = kPi * (4 * r + d) * (2 * r - d) * (2 * r - d) / 12.0;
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

TEST(ClumpShape, SphereSilhouetteIsACircle) {
  const ProjectionIndices p = projection_indices({"one", {{0, 0, 0}}, {0.01}}, 20);
  EXPECT_NEAR(p.circularity_mean, 1.0, 5e-3);  // raster area against the exact perimeter
  EXPECT_NEAR(p.axis_ratio_mean, 1.0, 5e-3);
}

// A chain of three touching spheres is elongated and not round; a flat view of it would give
// b/a = 1/3, random views give more.
TEST(ClumpShape, ChainSilhouetteIsElongated) {
  const ProjectionIndices p = projection_indices({"chain", {{-0.02, 0, 0}, {0, 0, 0}, {0.02, 0, 0}}, {0.01, 0.01, 0.01}}, 200);
  EXPECT_LT(p.axis_ratio_mean, 0.7);
  EXPECT_GT(p.axis_ratio_mean, 1.0 / 3.0);
  EXPECT_LT(p.circularity_mean, 0.9);
}

// The shipped templates: Kumara's 4-sphere clump keeps the indices of their Table 3 it was chosen
// for, and McDowell & Li's tetrahedral clump has the longest axis d50 and an isotropic inertia.
TEST(ClumpShape, ShippedTemplates) {
  const ClumpTemplate k = read_clump_template(DEMCAL_SOURCE_DIR "/experiments/shapes/kumara_clump4.csv");
  const ProjectionIndices pk = projection_indices(k, 400);
  EXPECT_NEAR(pk.circularity_mean, 0.819, 0.01);
  EXPECT_NEAR(pk.axis_ratio_mean, 0.826, 0.01);
  const ClumpTemplate m = find_clump_template("mcdowell_tetra10", DEMCAL_SOURCE_DIR "/experiments/shapes");
  ASSERT_EQ(m.radius_m.size(), 10u);
  double longest = 0;
  for (size_t i = 0; i < 10; ++i)
    for (size_t j = 0; j < 10; ++j) longest = std::max(longest, norm(m.centre_m[i] - m.centre_m[j]) + m.radius_m[i] + m.radius_m[j]);
  EXPECT_NEAR(longest, 13.33e-3, 1e-9);
  const ClumpMassProperties p = union_mass_properties(m);
  EXPECT_NEAR(p.principal_inertia_m5[0], p.principal_inertia_m5[2], 4 * (p.inertia_error_m5[0] + p.inertia_error_m5[2]));
}

TEST(ClumpShape, BadTemplateFilesNameTheLine) {
  const std::string dir = ::testing::TempDir();
  const std::string bad = dir + "/demcal_bad_template.csv";
  std::ofstream(bad) << "x_m,y_m,z_m,radius_m\n0,0,0,0.01\n0,0,zero,0.01\n";
  try {
    read_clump_template(bad);
    FAIL() << "no error";
  } catch (const SpecError& e) {
    EXPECT_NE(std::string(e.what()).find("demcal_bad_template.csv:3"), std::string::npos) << e.what();
  }
  std::ofstream(bad) << "x_m,y_m,radius_m\n0,0,0.01\n";
  EXPECT_THROW(read_clump_template(bad), SpecError);
  std::ofstream(bad) << "x_m,y_m,z_m,radius_m\n0,0,0,-0.01\n";
  EXPECT_THROW(read_clump_template(bad), SpecError);
  EXPECT_THROW(find_clump_template("no_such_shape", DEMCAL_SOURCE_DIR "/experiments/shapes"), SpecError);
}
