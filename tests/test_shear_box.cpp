// Wall blocks (engine/wall_blocks.hpp) against the plane walls and the geometry of faces, seams,
// corners and edges; the direct shear box (experiments/shear_box.hpp): frictionless grains resist
// little and steadily, frictional ones much; the top plate holds the normal stress; forces on the
// walls balance those on the grains; no grain leaves the box; the bits do not depend on threads;
// bad [shear_box] keys and impossible boxes are refused by name.
#include <gtest/gtest.h>

#include <cmath>

#include "contact_linear.hpp"
#include "helpers.hpp"
#include "shear_box.hpp"

using namespace demcal;
using namespace demcal::testing;

namespace {

const std::string kBoxSpec = DEMCAL_SOURCE_DIR "/experiments/ngo/fouling_shear_box.toml";

WallBlock block(Vec3 lo, Vec3 hi) { return WallBlock{lo, hi, {}, {}}; }

// One sphere of radius r at p in a cell whose planes are out of reach, with the given blocks.
Vec3 force_from_blocks(const Model& m, Vec3 p, double r, const std::vector<WallBlock>& blocks) {
  State s = manual_state(m, {r}, {p}, -10, 10);
  s.walls.blocks = blocks;
  compute_forces(m, s, false);
  return s.force_n[0];
}

double wall_force(const Model& m, double r, double overlap) { return linear_wall_force(m.law, r, overlap).force_n; }

}  // namespace

TEST(WallBlocks, AFaceActsAsThePlaneWall) {
  const Model m = plain_model();
  const double r = 0.01;
  State plane = manual_state(m, {r}, {{0.0095, 0.3, 0.4}}, 0.0, 10.0);
  compute_forces(m, plane, false);
  const Vec3 f = force_from_blocks(m, {0.0095, 0.3, 0.4}, r, {block({-1, -5, -5}, {0, 5, 5})});
  EXPECT_GT(plane.force_n[0].x, 0.0);
  EXPECT_EQ(f.x, plane.force_n[0].x);  // the same law, the same overlap: the same bits
  EXPECT_EQ(f.y, 0.0);
  EXPECT_EQ(f.z, 0.0);
}

// Two flush blocks (a box side's halves at zero displacement): a sphere over the joint, at any
// height, feels the one face, not the face plus the other block's edge.
TEST(WallBlocks, AFlushSeamGivesOneContact) {
  const Model m = plain_model();
  const double r = 0.01, x = 0.008;
  const std::vector<WallBlock> halves = {block({-1, -5, -5}, {0, 5, 0.5}), block({-1, -5, 0.5}, {0, 5, 5})};
  for (double dz : {0.0, 1e-6, 1e-4, 0.003, 0.0059, -0.002}) {
    const Vec3 f = force_from_blocks(m, {x, 0.2, 0.5 + dz}, r, halves);
    EXPECT_NEAR(f.x, wall_force(m, r, r - x), 1e-12 * wall_force(m, r, r - x)) << "dz " << dz;
    EXPECT_NEAR(f.z, 0.0, 1e-12 * wall_force(m, r, r - x)) << "dz " << dz;
  }
}

// A sphere in a concave corner (floor and side) touches both, each with its own overlap.
TEST(WallBlocks, AConcaveCornerKeepsBothContacts) {
  const Model m = plain_model();
  const double r = 0.01;
  const std::vector<WallBlock> corner = {block({-1, -5, -1}, {5, 5, 0}), block({-1, -5, -1}, {0, 5, 5})};
  const Vec3 f = force_from_blocks(m, {0.009, 0.1, 0.008}, r, corner);
  EXPECT_NEAR(f.x, wall_force(m, r, r - 0.009), 1e-12);
  EXPECT_NEAR(f.z, wall_force(m, r, r - 0.008), 1e-12);
}

// Over a block's edge (the upper box's trailing side seen from below the split) the push is along
// the line from the edge to the centre, with the overlap of that distance.
TEST(WallBlocks, AConvexEdgePushesFromTheEdge) {
  const Model m = plain_model();
  const double r = 0.01, a = 0.004, b = 0.006;  // centre offsets from the edge along x and -z
  const Vec3 f = force_from_blocks(m, {a, 0.2, 0.5 - b}, r, {block({-1, -5, 0.5}, {0, 5, 5})});
  const double dist = std::hypot(a, b), fn = wall_force(m, r, r - dist);
  EXPECT_NEAR(f.x, fn * a / dist, 1e-12 * fn);
  EXPECT_NEAR(f.z, -fn * b / dist, 1e-12 * fn);
  // A centre that went into a block is pushed out through the nearest face.
  const Vec3 inside = force_from_blocks(m, {-0.002, 0.2, 0.3}, r, {block({-1, -5, -5}, {0, 5, 5})});
  EXPECT_NEAR(inside.x, wall_force(m, r, r + 0.002), 1e-12 * inside.x);
}

namespace {

struct BoxRun {
  ShearBoxResult result;
  double worst_balance = 0;    // largest |sum of forces on grains and walls| / sum of their magnitudes, over the rows
  bool grain_outside = false;  // a sphere's centre outside the two halves (by more than its radius) at a row
};

// A small box: 500 spheres of 5 mm in a 45 mm box, sheared to 6 %.
BoxRun run_box(double friction_deg, int threads = 1, double damping = 0.2) {
  const TriaxialSpec spec = load_spec(kBoxSpec, {{"sample.particles", "500"}, {"sample.diameter_m", "0.005"},
                                                 {"material.damping", std::to_string(damping)},
                                                 {"material.friction_deg", std::to_string(friction_deg)},
                                                 {"triaxial.compaction_friction_deg", std::to_string(friction_deg)}});
  const ShearBoxOptions o = load_shear_box_options(
      kBoxSpec, {{"shear_box.length_m", "0.045"}, {"shear_box.width_m", "0.045"}, {"shear_box.final_shear_strain", "0.06"}});
  BoxRun out;
  auto observe = [&](const Model&, const State& s, const ShearRow& row) {
    Vec3 sum{};
    double magnitude = 0;
    for (size_t i = 0; i < s.size(); ++i) sum += s.force_n[i], magnitude += norm(s.force_n[i]);
    for (int k = 0; k < 6; ++k) {  // what the grains exert on the planes, along the outward normal
      Vec3 f{};
      f[k / 2] = k % 2 == 0 ? -s.walls.force_n[k] : s.walls.force_n[k];
      sum += f, magnitude += std::abs(s.walls.force_n[k]);
    }
    for (const WallBlock& b : s.walls.blocks) sum += b.force_n, magnitude += norm(b.force_n);
    out.worst_balance = std::max(out.worst_balance, norm(sum) / magnitude);
    const double split = s.walls.blocks[upper_back].lo_m.z, d = row.shear_displacement_m;
    for (size_t i = 0; i < s.size(); ++i) {
      const Vec3 p = s.position_m[i];
      const double r = s.radius_m[i], shift = p.z > split ? d : 0.0;
      if (p.x < shift - r || p.x > o.length_m + shift + r || p.y < -r || p.y > o.width_m + r || p.z < -r ||
          p.z > s.walls.position_m[5] + r)
        out.grain_outside = true;
    }
  };
  out.result = run_shear_box(spec, o, 1, {}, threads, observe);
  return out;
}

double drive_over_reaction(const ShearBoxResult& r) {
  double drive = 0, reaction = 0;
  for (const ShearRow& row : r.curve) drive += row.drive_shear_stress_pa, reaction += row.shear_stress_pa;
  return drive / reaction;
}

double mean(const std::vector<double>& v) {
  double s = 0;
  for (double x : v) s += x;
  return s / v.size();
}

}  // namespace

TEST(ShearBox, FrictionlessGrainsResistLittleAndSteadilyFrictionalOnesMuch) {
  const BoxRun smooth = run_box(0.0), rough = run_box(30.0);
  ASSERT_TRUE(smooth.result.ok()) << smooth.result.outcome.text();
  ASSERT_TRUE(rough.result.ok()) << rough.result.outcome.text();
  std::vector<double> smooth_ratio, rough_ratio;
  for (const ShearRow& r : smooth.result.curve)
    if (r.shear_strain >= 0.02) smooth_ratio.push_back(r.stress_ratio);
  for (const ShearRow& r : rough.result.curve)
    if (r.shear_strain >= 0.02) rough_ratio.push_back(r.stress_ratio);
  ASSERT_GE(smooth_ratio.size(), 10u);
  double sd = 0;
  for (double x : smooth_ratio) sd += (x - mean(smooth_ratio)) * (x - mean(smooth_ratio)) / (smooth_ratio.size() - 1);
  sd = std::sqrt(sd);
  // Frictionless spheres still resist through the geometry of the packing (about 0.1 in periodic
  // simple shear, Peyneau & Roux 2008; more in a box nine grains wide: 0.23 here), far less than
  // at 30 degrees (0.45 here).
  EXPECT_LT(mean(smooth_ratio), 0.3);
  EXPECT_GT(mean(rough_ratio), 0.4);
  EXPECT_GT(mean(rough_ratio) - mean(smooth_ratio), 0.15);
  EXPECT_LT(sd, 0.05);  // near-constant once sheared
  for (const BoxRun* run : {&smooth, &rough}) {
    const ShearBoxMetrics m = shear_box_metrics(run->result.curve, 25e3);
    EXPECT_LT(m.normal_stress_max_deviation, 0.02);  // the top plate holds sigma_n
    EXPECT_LT(run->worst_balance, 1e-9);             // Newton's third law, grains against every wall
    EXPECT_FALSE(run->grain_outside);
    // The drive exceeds what crosses the shear plane by the damping's drag on the moving half.
    EXPECT_GT(drive_over_reaction(run->result), 1.0);
    EXPECT_LT(drive_over_reaction(run->result), 1.06);
    EXPECT_NEAR(run->result.split_height_m, 0.5 * run->result.height_m, 1e-15);
  }
}

// The drive and the shear plane's force differ by Cundall damping's drag on the grains carried by
// the upper half, and by nothing else: at a hundredth of the damping they agree within 1 %.
TEST(ShearBox, DriveAndReactionDifferByTheDampingDragAlone) {
  const BoxRun light = run_box(0.0, 1, 0.01);
  ASSERT_TRUE(light.result.ok()) << light.result.outcome.text();
  EXPECT_NEAR(drive_over_reaction(light.result), 1.0, 0.01);
  EXPECT_LT(light.worst_balance, 1e-9);
}

TEST(ShearBox, SameBitsOnOneAndTwoThreads) {
  const BoxRun one = run_box(20.0, 1), two = run_box(20.0, 2);
  ASSERT_TRUE(one.result.ok() && two.result.ok());
  ASSERT_EQ(one.result.curve.size(), two.result.curve.size());
  for (size_t k = 0; k < one.result.curve.size(); ++k)
    for (int c = 0; c < kShearColumnCount; ++c)
      ASSERT_EQ(one.result.curve[k].*kShearColumnInfo[c].member, two.result.curve[k].*kShearColumnInfo[c].member) << "row " << k << " " << kShearColumnInfo[c].name;
}

TEST(ShearBox, RefusesBadKeysAndImpossibleBoxes) {
  try {
    load_shear_box_options(kBoxSpec, {{"shear_box.lenght_m", "0.06"}});
    FAIL() << "an unknown key was accepted";
  } catch (const SpecError& e) {
    EXPECT_NE(std::string(e.what()).find("shear_box.lenght_m"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("length_m"), std::string::npos) << e.what();
  }
  EXPECT_THROW(load_shear_box_options(kBoxSpec, {{"shear_box.final_shear_strain", "0.8"}}), SpecError);
  EXPECT_THROW(load_shear_box_options(kBoxSpec, {{"shear_box.normal_stress_pa", "-5"}}), SpecError);
  const TriaxialSpec spec = load_spec(kBoxSpec);
  const ShearBoxOptions narrow = load_shear_box_options(kBoxSpec, {{"shear_box.width_m", "0.01"}});
  const ShearBoxResult r = run_shear_box(spec, narrow, 1);
  EXPECT_EQ(r.outcome.status, RunStatus::bad_input);
  EXPECT_NE(r.outcome.reason.find("shear_box.length_m"), std::string::npos) << r.outcome.reason;
  EXPECT_EQ(r.consolidation_steps, 0);
  // YADE's Mindlin rolling convention turns moments at walls, which the box's blocks do not carry.
  const TriaxialSpec rolling = load_spec(kBoxSpec, {{"material.rolling_convention", "\"yade_mindlin\""},
                                                    {"material.rolling_stiffness_nm_per_rad", "1e-3"},
                                                    {"material.rolling_friction", "0.3"}});
  const ShearBoxResult refused = run_shear_box(rolling, load_shear_box_options(kBoxSpec, {}), 1);
  EXPECT_EQ(refused.outcome.status, RunStatus::bad_input);
  EXPECT_NE(refused.outcome.reason.find("material.rolling_convention"), std::string::npos) << refused.outcome.reason;
}
