// Lab target files: good ones read, bad ones fail naming file and line.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "lab_curve.hpp"

using namespace demcal;
namespace fs = std::filesystem;

namespace {
std::string file_with(const std::string& name, const std::string& text) {
  const fs::path p = fs::temp_directory_path() / ("demcal_lab_" + name + ".csv");
  std::ofstream(p) << text;
  return p.string();
}
std::string error_of(const std::string& path, double pa = 50e3) {
  try {
    read_lab_curve(path, pa);
  } catch (const SpecError& e) {
    return e.what();
  }
  return "";
}
#define EXPECT_HAS(h, n) EXPECT_NE((h).find(n), std::string::npos) << (h)
}  // namespace

TEST(LabCurve, ReadsColumnsInAnyOrderWithComments) {
  const auto p = file_with("good", "# made by hand\nq_pa,axial_strain,volumetric_strain\n0,0,0\n1000,0.01,0.001\n1500,0.02,0.0015\n");
  LabCurve c = read_lab_curve(p, 50e3);
  ASSERT_EQ(c.axial_strain.size(), 3u);
  EXPECT_DOUBLE_EQ(c.q_pa[2], 1500);
  EXPECT_DOUBLE_EQ(c.axial_strain[1], 0.01);
  EXPECT_DOUBLE_EQ(c.volumetric_strain[2], 0.0015);
  EXPECT_DOUBLE_EQ(read_lab_target(p + "@80e3").confining_pa, 80e3);
}

TEST(LabCurve, MissingColumn) {
  const auto p = file_with("nocol", "axial_strain,q\n0,0\n0.01,1\n");
  auto e = error_of(p);
  EXPECT_HAS(e, p + ":1:");
  EXPECT_HAS(e, "q_pa");
}

TEST(LabCurve, NonNumericCell) {
  const auto p = file_with("nonnum", "axial_strain,q_pa\n0,0\n0.01,abc\n");
  auto e = error_of(p);
  EXPECT_HAS(e, p + ":3:");
  EXPECT_HAS(e, "'abc'");
}

TEST(LabCurve, NonIncreasingStrain) {
  const auto p = file_with("order", "axial_strain,q_pa\n0,0\n0.02,1\n0.01,2\n");
  EXPECT_HAS(error_of(p), p + ":4:");
  EXPECT_HAS(error_of(p), "increase");
}

TEST(LabCurve, WrongRowLength) { EXPECT_HAS(error_of(file_with("len", "axial_strain,q_pa\n0,0,5\n")), ":2:"); }

TEST(LabCurve, EmptyAndMissingFiles) {
  EXPECT_HAS(error_of(file_with("empty", "")), "empty");
  EXPECT_HAS(error_of(file_with("comments", "# nothing\n\n")), "empty");
  EXPECT_HAS(error_of(file_with("onerow", "axial_strain,q_pa\n0,0\n")), "at least 2");
  EXPECT_HAS(error_of("/nonexistent/lab.csv"), "/nonexistent/lab.csv");
  EXPECT_THROW(read_lab_target("lab.csv"), SpecError);
  EXPECT_THROW(read_lab_target("lab.csv@-5"), SpecError);
}

// Asperity breakage as a target: an optional fraction column, refused outside [0, 1].
TEST(LabCurve, BrokenBondFractionColumn) {
  const auto p = file_with("broken", "axial_strain,q_pa,broken_bond_fraction\n0.01,1000,0.1\n0.02,1500,0.25\n");
  const LabCurve c = read_lab_curve(p, 200e3);
  ASSERT_EQ(c.broken_bond_fraction.size(), 2u);
  EXPECT_DOUBLE_EQ(c.broken_bond_fraction[1], 0.25);
  EXPECT_TRUE(c.volumetric_strain.empty());
  EXPECT_HAS(error_of(file_with("broken_bad", "axial_strain,q_pa,broken_bond_fraction\n0.01,1000,0.1\n0.02,1500,25\n")),
             ":3: broken_bond_fraction is a fraction");
}
