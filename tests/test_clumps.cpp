// Rigid clumps in the engine: a free clump keeps its momenta, energy and shape; two clumps that
// collide conserve linear and angular momentum; no contacts inside a clump; clump samples.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdlib>

#include "clump_template.hpp"
#include "helpers.hpp"
#include "triaxial.hpp"

using namespace demcal;
using namespace demcal::testing;

namespace {
ClumpTemplate kumara() { return read_clump_template(DEMCAL_SOURCE_DIR "/experiments/shapes/kumara_clump4.csv"); }

State two_clumps(const Model& m, double gap, Vec3 v, Vec3 spin) {
  Cloud cloud;
  cloud.radius_m = {0.05, 0.05};
  cloud.centre_m = {{0.35, 0.5, 0.5}, {0.35 + 0.1 + gap, 0.52, 0.49}};
  cloud.box_m = {1.0, 1.0, 1.0};
  const ClumpTemplate t = kumara();
  Rng rng(11, RngStream::shuffle);
  State s = make_clump_state(m, cloud, t, union_mass_properties(t), rng);
  s.clumps.velocity_m_s[0] = v;
  s.clumps.velocity_m_s[1] = -1.0 * v;
  s.clumps.rotation[0].momentum_body = spin;
  s.friction_tan = std::tan(0.5);
  return s;
}

double member_distance(const State& s, uint32_t a, uint32_t b) { return norm(s.position_m[a] - s.position_m[b]); }
}  // namespace

TEST(Clumps, SampleReplacesEverySphereByAClumpOfEqualVolume) {
  Model m = plain_model();
  const ClumpTemplate t = kumara();
  const ClumpMassProperties p = union_mass_properties(t);
  Rng sizes(3, RngStream::sizes), cloud_rng(3, RngStream::cloud), orient(3, RngStream::shuffle);
  SizeDistribution d;
  d.diameter_m = 0.1;
  d.spread = 0.2;
  const auto radii = sample_radii(d, 60, sizes);
  const Cloud cloud = random_cloud(radii, 0.25, cloud_rng);
  const State s = make_clump_state(m, cloud, t, p, orient);
  ASSERT_EQ(s.clumps.size(), 60u);
  EXPECT_EQ(s.size(), 60u * t.radius_m.size());
  double sphere_volume = 0;
  for (double r : radii) sphere_volume += 4.0 / 3.0 * kPi * r * r * r;
  EXPECT_NEAR(s.solid_volume_m3, sphere_volume, 1e-12 * sphere_volume);  // the union volumes
  // No pair of one clump is in the neighbour list.
  for (size_t i = 0; i < s.size(); ++i)
    for (uint32_t k = s.neighbors.row_start[i]; k < s.neighbors.row_start[i + 1]; ++k)
      EXPECT_NE(s.clump_of[i], s.clump_of[s.neighbors.partner[k]]);
}

// Away from everything and undamped, a spinning, moving clump keeps its linear and angular
// momentum, its kinetic energy, and the distances between its members.
TEST(Clumps, FreeClumpKeepsMomentaEnergyAndShape) {
  Model m = plain_model(1e7, 0.25, 0.0);
  State s = two_clumps(m, 0.3, {0.2, -0.1, 0.05}, {0.0, 0.0, 0.0});
  s.clumps.velocity_m_s[1] = {};
  s.clumps.rotation[0].momentum_body = {2e-4, -5e-4, 3e-4};
  const Vec3 p0 = total_momentum(s), l0 = total_angular_momentum(s);
  const double e0 = kinetic_energy_j(s), d01 = member_distance(s, 0, 1), d23 = member_distance(s, 2, 3);
  for (int k = 0; k < 5000; ++k) step(m, s, false);
  const Vec3 p1 = total_momentum(s), l1 = total_angular_momentum(s);
  EXPECT_NEAR(norm(p1 - p0), 0.0, 1e-12 * norm(p0));
  EXPECT_NEAR(norm(l1 - l0), 0.0, 1e-9 * norm(l0));
  EXPECT_NEAR(kinetic_energy_j(s), e0, 1e-6 * e0);
  EXPECT_NEAR(member_distance(s, 0, 1), d01, 1e-12);
  EXPECT_NEAR(member_distance(s, 2, 3), d23, 1e-12);
  EXPECT_NEAR(norm(s.clumps.position_m[0] - Vec3{0.35, 0.5, 0.5}), 0.05 * norm(Vec3{0.2, -0.1, 0.05}), 1e-12);  // moved 0.05 s
}

// Two clumps thrown at each other, one spinning, undamped: their contacts act between member
// spheres and on the clumps' centroids; momentum is conserved exactly, angular momentum to the
// integrator's accuracy, and they touched.
TEST(Clumps, CollisionConservesMomentumAndAngularMomentum) {
  Model m = plain_model(1e7, 0.25, 0.0);
  m.dt_s = 2e-5;
  // 0.05 m apart as spheres, so that no orientation makes the clumps overlap at the start.
  State s = two_clumps(m, 0.05, {0.5, 0.0, 0.0}, {0.0, 0.0, 1e-3});
  ASSERT_TRUE(s.neighbors.partner.empty()) << "the clumps start in reach of each other";
  const Vec3 p0 = total_momentum(s), l0 = total_angular_momentum(s);
  // Scales: the momentum of one clump, and that times the cell size.
  const double p_scale = 0.5 / s.clumps.inv_mass[0], l_scale = p_scale * 1.0;
  long touching = 0;
  for (int k = 0; k < 6000; ++k) {
    step(m, s, true);
    touching += s.stats.contacts_pp > 0;
  }
  EXPECT_GT(touching, 10);
  const Vec3 p1 = total_momentum(s), l1 = total_angular_momentum(s);
  EXPECT_NEAR(norm(p1 - p0), 0.0, 1e-12 * p_scale);
  EXPECT_NEAR(norm(l1 - l0), 0.0, 1e-6 * l_scale);
  EXPECT_LT(s.clumps.velocity_m_s[0].x, 0.45);   // the collision slowed (or turned back) the first clump
  EXPECT_LT(kinetic_energy_j(s), 1.01 * 2 * 0.5 * p_scale * 0.5);  // and made no energy
}

namespace {
const std::string kSpecPath = DEMCAL_SOURCE_DIR "/experiments/jimenez/clean_ballast.toml";
std::vector<Override> dense_small(const std::string& shape) {
  std::vector<Override> o = {{"sample.particles", "150"}, {"triaxial.compaction_friction_deg", "0"},
                             {"triaxial.strain_rate_per_s", "0.02"}, {"triaxial.final_axial_strain", "0.05"},
                             {"material.friction_deg", "25"}, {"material.young_pa", "30e6"}, {"sample.shape", shape}};
  if (shape == "\"clump\"") o.push_back({"sample.clump_template", "\"kumara_clump4\""});
  return o;
}
}  // namespace

// Kumara & Hayano's finding at test size: the same micro-parameters and cloud, with every sphere
// replaced by their 4-sphere clump, give a much higher peak friction angle.
TEST(Clumps, ClumpSampleIsStrongerThanSpheres) {
  const TriaxialResult spheres = run_triaxial(load_spec(kSpecPath, dense_small("\"sphere\"")), 5);
  const TriaxialResult clumps = run_triaxial(load_spec(kSpecPath, dense_small("\"clump\"")), 5);
  ASSERT_TRUE(spheres.ok()) << spheres.outcome.text();
  ASSERT_TRUE(clumps.ok()) << clumps.outcome.text();
  double ps = 0, pc = 0;
  for (const CurveRow& r : spheres.curve) ps = std::max(ps, r.phi_mob_deg);
  for (const CurveRow& r : clumps.curve) pc = std::max(pc, r.phi_mob_deg);
  if (std::getenv("DEMCAL_DEBUG")) std::printf("peak phi spheres %.2f, clumps %.2f\n", ps, pc);
  EXPECT_GT(pc, ps + 8.0);
  EXPECT_GT(clumps.curve.front().void_ratio, 0.0);
}

TEST(Clumps, SpecErrorsNameTheKey) {
  auto message = [](std::vector<Override> o) {
    try {
      load_spec(kSpecPath, o);
    } catch (const SpecError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_NE(message({{"sample.shape", "\"clump\""}}).find("sample.clump_template"), std::string::npos);
  EXPECT_NE(message({{"sample.clump_template", "\"kumara_clump4\""}}).find("sample.clump_template"), std::string::npos);
  EXPECT_NE(message({{"sample.shape", "\"clump\""}, {"sample.clump_template", "\"no_such\""}}).find("shipped: "), std::string::npos);
  EXPECT_NE(message({{"sample.shape", "\"cube\""}}).find("sample.shape"), std::string::npos);
  // The template's geometry is part of the hashed spec.
  const TriaxialSpec c = load_spec(kSpecPath, dense_small("\"clump\""));
  EXPECT_NE(c.canonical_toml.find("# clump template geometry"), std::string::npos);
}

// Dropped on the floor under gravity, with damping, a clump comes to rest on it: no kinetic
// energy left, the floor carries its weight, and it rests on more than one member (it tipped over
// onto a face rather than balancing on one sphere).
TEST(Clumps, ClumpDroppedOnAWallSettles) {
  Model m = plain_model(1e7, 0.25, 0.3);
  m.gravity_m_s2 = {0, 0, -9.81};
  m.dt_s = 2e-5;
  Cloud cloud;
  cloud.radius_m = {0.05};
  cloud.centre_m = {{0.5, 0.5, 0.2}};
  cloud.box_m = {1.0, 1.0, 1.0};
  const ClumpTemplate t = kumara();
  Rng rng(4, RngStream::shuffle);
  State s = make_clump_state(m, cloud, t, union_mass_properties(t), rng);
  s.friction_tan = std::tan(0.5);
  for (int k = 0; k < 150000; ++k) step(m, s, false);
  const double weight = 9.81 / s.clumps.inv_mass[0];
  if (std::getenv("DEMCAL_DEBUG")) std::printf("KE %g J, floor %g N, weight %g N, centroid z %g\n", kinetic_energy_j(s), s.walls.force_n[4], weight, s.clumps.position_m[0].z);
  EXPECT_LT(kinetic_energy_j(s), 1e-9 * weight * 0.1);
  EXPECT_NEAR(s.walls.force_n[4], weight, 1e-3 * weight);  // the bottom wall (z-)
  int touching = 0;
  for (size_t i = 0; i < s.size(); ++i) touching += s.position_m[i].z < s.radius_m[i];
  EXPECT_GE(touching, 2);
  EXPECT_LT(s.clumps.position_m[0].z, 0.2);
}
