// The heap test (experiments/heap.hpp): the flank fit recovers the angle of a synthetic cone; a
// heap of frictional spheres comes to rest with a slope that grows with friction; bad [heap] keys
// are refused by name.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>

#include "heap.hpp"
#include "vec3.hpp"

using namespace demcal;

namespace {
const std::string kSpheres = DEMCAL_SOURCE_DIR "/experiments/jimenez/clean_ballast.toml";
}  // namespace

// Spheres filling a cone of base radius R and slope 30 degrees, resting on a floor at z = 0.1: the
// rings' highest tops lie on the cone, and the fit returns its angle.
TEST(Heap, FlankFitRecoversAConesAngle) {
  const double angle = 30.0 * kPi / 180.0, base = 1.0, r = 0.01, floor = 0.1;
  const double height = base * std::tan(angle);
  std::vector<Vec3> pos;
  std::vector<double> rad;
  Rng rng(7, RngStream::cloud);
  for (int k = 0; k < 40000; ++k) {
    const double rho = base * std::sqrt(rng.uniform()), phi = 2 * kPi * rng.uniform();
    const double top = height - rho * std::tan(angle);
    pos.push_back({2 + rho * std::cos(phi), 3 + rho * std::sin(phi), floor + rng.uniform(0, top) - r});
    rad.push_back(r);
  }
  HeapResult h;
  measure_heap(pos, rad, 2, 3, floor, 0.05, h);
  ASSERT_TRUE(h.ok()) << h.outcome.text();
  EXPECT_NEAR(h.angle_deg, 30.0, 1.0);
  EXPECT_LT(h.angle_se_deg, 1.0);
  EXPECT_NEAR(h.height_m, height, 0.05 * height);
  EXPECT_NEAR(h.toe_radius_m, base, 0.06);
}

TEST(Heap, FlatLayerHasNoFlank) {
  std::vector<Vec3> pos;
  std::vector<double> rad;
  for (int i = 0; i < 50; ++i) pos.push_back({0.02 * i, 0, 0.01}), rad.push_back(0.01);
  HeapResult h;
  measure_heap(pos, rad, 0, 0, 0, 0.02, h);
  EXPECT_FALSE(h.ok());
  EXPECT_EQ(h.outcome.status, RunStatus::failed);
  EXPECT_NE(h.outcome.reason.find("no flank"), std::string::npos);
}

// 500 spheres (the Jimenez ballast, E = 15 MPa) released from a column onto the carpet come to
// rest, every grain above the carpet. Nearly frictionless ones spread into a low mound; frictional
// ones with rolling resistance stand in a steep heap.
TEST(Heap, SphereHeapComesToRestAndSteepensWithFrictionAndRollingResistance) {
  HeapOptions o = default_heap_options();
  o.release_speed_m_s = 0.2;
  const std::vector<Override> cases[2] = {
      {{"sample.particles", "500"}, {"material.friction_deg", "2"}},
      {{"sample.particles", "500"}, {"material.friction_deg", "30"}, {"material.rolling_stiffness", "0.5"}, {"material.rolling_friction", "0.5"}}};
  double angle[2];
  for (int k = 0; k < 2; ++k) {
    const HeapResult h = run_heap(load_spec(kSpheres, cases[k]), o, 3);
    ASSERT_TRUE(h.ok()) << h.outcome.text();
    EXPECT_EQ(h.grains, 500u);
    EXPECT_EQ(h.sphere_position_m.size(), 500u);
    for (const Vec3& p : h.sphere_position_m) EXPECT_GT(p.z, h.floor_m);  // none sank through the carpet
    angle[k] = h.angle_deg;
    if (k == 1) {
      EXPECT_FALSE(h.touched_walls);
    }
    if (std::getenv("DEMCAL_DEBUG")) std::printf("case %d: angle %.2f +- %.2f, cone %.2f\n", k, h.angle_deg, h.angle_se_deg, h.cone_angle_deg);
  }
  EXPECT_LT(angle[0], 20.0);
  EXPECT_GT(angle[1], angle[0] + 15.0);
  EXPECT_LT(angle[1], 45.0);
}

TEST(Heap, BadHeapKeysNameTheKey) {
  const std::string path = (std::filesystem::temp_directory_path() / "demcal_test_heap.toml").string();
  auto message = [&](const std::string& heap_table, std::vector<Override> o) {
    std::ifstream in(kSpheres);
    std::ofstream(path) << in.rdbuf() << "\n[heap]\n" << heap_table;
    try {
      load_heap_options(path, o);
      load_spec(path);
    } catch (const SpecError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_EQ(message("release_speed_m_s = 0.1\n", {}), "");
  EXPECT_NE(message("release_speed = 0.1\n", {}).find("heap.release_speed"), std::string::npos);
  EXPECT_NE(message("release_speed_m_s = -1\n", {}).find("heap.release_speed_m_s"), std::string::npos);
  EXPECT_NE(message("gravity_m_s2 = \"high\"\n", {}).find("expected a number"), std::string::npos);
  EXPECT_NE(message("", {{"heap.column_aspect_ratio", "tall"}}).find("heap.column_aspect_ratio"), std::string::npos);
  EXPECT_NE(message("", {{"heap.nothing", "1"}}).find("unknown key"), std::string::npos);
}
