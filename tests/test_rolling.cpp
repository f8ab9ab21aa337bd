// Rolling resistance (contact_rolling.hpp), a sub-model of both contact laws, in both conventions:
// the elastic rolling spring, its plastic limit and elastic unloading, free twisting, each law's kr
// and lever against hand-computed values, the walls' moments of YADE's Mindlin convention, angular
// momentum conservation, bounded energy, and the higher strength it gives a sample.
#include <gtest/gtest.h>

#include <cmath>

#include "contact_hertz_mindlin.hpp"
#include "contact_linear.hpp"
#include "contact_rolling.hpp"
#include "helpers.hpp"
#include "triaxial.hpp"

using namespace demcal;
using namespace demcal::testing;

namespace {
// Two spheres of radii ri, rj touching along x with the given overlap, neither moving.
State pair_state(const Model& m, double ri, double rj, double overlap) {
  return manual_state(m, {ri, rj}, {{0.3, 0.5, 0.5}, {0.3 + ri + rj - overlap, 0.5, 0.5}}, 0, 1);
}

// The rolling moment on sphere 0 after `calls` force stages at fixed positions and spins.
Vec3 moment_after(const Model& m, State& s, Vec3 wi, Vec3 wj, int calls) {
  s.angular_velocity[0] = wi, s.angular_velocity[1] = wj;
  for (int k = 0; k < calls; ++k) compute_forces(m, s, false);
  return s.neighbors.rolling_moment_nm[0];
}
}  // namespace

// Below the limit the moment is -kr times the relative bending rotation; kr = 156.25 N m/rad here.
TEST(Rolling, ElasticMomentIsStiffnessTimesRelativeRotation) {
  Vec3 m{};
  const double dt = 1e-5;
  for (int k = 0; k < 10; ++k) update_rolling_moment(156.25, 0.5 * 100.0 * 0.05, dt, {1, 0, 0}, {0, 1, 0}, {0, -1, 0}, m);
  // Relative rotation 2 rad/s x 1e-4 s about y.
  EXPECT_NEAR(m.y, -156.25 * 2e-4, 1e-12);
  EXPECT_EQ(m.x, 0.0);
  EXPECT_EQ(m.z, 0.0);
}

// Past the limit the moment stays at the limit, opposing the relative rotation; no normal force, no moment.
TEST(Rolling, MomentIsCappedAtItsLimit) {
  Vec3 m{};
  const Vec3 wi{0, 3, 4};
  const double limit = 0.4 * 100.0 * 0.05;
  for (int k = 0; k < 20000; ++k) update_rolling_moment(156.25, limit, 1e-5, {1, 0, 0}, wi, {}, m);
  EXPECT_NEAR(norm(m), limit, 1e-12);
  EXPECT_NEAR(dot(m, wi) / (norm(m) * norm(wi)), -1.0, 1e-12);
  update_rolling_moment(156.25, 0.0, 1e-5, {1, 0, 0}, wi, {}, m);
  EXPECT_EQ(norm(m), 0.0);
}

// Once at the limit, turning back unloads elastically: |M| falls by kr per radian of reverse rotation.
TEST(Rolling, ReverseRotationUnloadsAlongTheElasticSlope) {
  const double kr = 200.0, limit = 1.5, dt = 1e-5;
  Vec3 m{};
  for (int k = 0; k < 20000; ++k) update_rolling_moment(kr, limit, dt, {0, 0, 1}, {2, 0, 0}, {}, m);
  ASSERT_NEAR(m.x, -limit, 1e-12);
  for (int k = 0; k < 100; ++k) update_rolling_moment(kr, limit, dt, {0, 0, 1}, {-2, 0, 0}, {}, m);
  EXPECT_NEAR(m.x, -limit + kr * 2.0 * 100 * dt, 1e-12);
  // and past zero it loads the other way, to the limit again
  for (int k = 0; k < 20000; ++k) update_rolling_moment(kr, limit, dt, {0, 0, 1}, {-2, 0, 0}, {}, m);
  EXPECT_NEAR(m.x, limit, 1e-12);
}

TEST(Rolling, TwistingAboutTheNormalIsFree) {
  Vec3 m{};
  for (int k = 0; k < 1000; ++k) update_rolling_moment(156.25, 2.0, 1e-5, {1, 0, 0}, {7, 0, 0}, {-2, 0, 0}, m);
  EXPECT_EQ(norm(m), 0.0);
}

// The linear law's relative spring: kr = alpha ks R1 R2 = 0.5 * (0.25 * 2 E R1 R2 / (R1 + R2)) * R1 R2,
// 156.25 N m/rad for E = 1e7 Pa, R = 0.05 m; its lever min(R1, R2).
TEST(Rolling, LinearRelativeSpringIsAlphaKsR1R2) {
  Model m = plain_model(1e7, 0.25, 0.0);
  m.law.rolling_stiffness = 0.5;
  m.dt_s = 1e-5;
  State s = pair_state(m, 0.05, 0.05, 1e-4);
  s.rolling_friction = 0.5;
  const Vec3 moment = moment_after(m, s, {0, 1, 0}, {0, -1, 0}, 10);
  EXPECT_NEAR(moment.y, -156.25 * 2e-4, 1e-12);
  EXPECT_EQ(LinearContact(m).relative_rolling_stiffness(0.05, 0.05, 0.1 - 1e-4), 156.25);
}

// Hertz-Mindlin's relative spring follows its ks = 8 G* sqrt(R* d), so kr grows with the overlap:
// written here from Johnson's formulas, not from the code.
TEST(Rolling, HertzMindlinRelativeSpringUsesTheMindlinStiffnessAtTheContact) {
  const double e = 1e9, nu = 0.25, ri = 0.05, rj = 0.04, alpha = 0.5, dt = 1e-6;
  const double g_star = (e / (2 * (1 + nu))) / (2 * (2 - nu)), e_star = e / (2 * (1 - nu * nu));
  const double r_star = ri * rj / (ri + rj);
  for (double overlap : {1e-5, 1e-4}) {
    Model m = hertz_model(e, nu);
    m.law.rolling_stiffness = alpha;
    State s = pair_state(m, ri, rj, overlap);
    s.rolling_friction = 0.4;
    const double a = std::sqrt(r_star * overlap);
    const double kr = alpha * 8 * g_star * a * ri * rj;
    const Vec3 moment = moment_after(m, s, {0, 2, 0}, {0, -1, 0}, 10);
    EXPECT_NEAR(moment.y, -kr * 3.0 * 10 * dt, 1e-9 * kr * 3e-5) << "overlap " << overlap;
    // The limit eta Fn min(R1, R2), Fn = (4/3) E* a d: spun on until it holds there.
    const Vec3 capped = moment_after(m, s, {0, 2000, 0}, {0, -1000, 0}, 20000);
    EXPECT_NEAR(norm(capped), 0.4 * (4.0 / 3.0) * e_star * a * overlap * rj, 1e-9) << "overlap " << overlap;
  }
}

// YADE's Mindlin convention: kr a constant whatever the overlap, limit eta |Fn| (R1 + R2)/2.
TEST(Rolling, YadeMindlinSpringIsConstantWithTheMeanRadiusLever) {
  const double e = 1e9, nu = 0.25, ri = 0.05, rj = 0.04, kr = 800, dt = 1e-6;
  const double e_star = e / (2 * (1 - nu * nu)), r_star = ri * rj / (ri + rj);
  for (double overlap : {1e-5, 1e-4}) {
    Model m = hertz_model(e, nu);
    m.law.rolling_convention = RollingConvention::yade_mindlin;
    m.law.rolling_stiffness_nm_per_rad = kr;
    m.law.rolling_stiffness = 0.5;  // not read by this convention
    State s = pair_state(m, ri, rj, overlap);
    s.rolling_friction = 0.4;
    const Vec3 moment = moment_after(m, s, {0, 0, 2}, {0, 0, -1}, 10);
    EXPECT_NEAR(moment.z, -kr * 3.0 * 10 * dt, 1e-15) << "overlap " << overlap;
    const double a = std::sqrt(r_star * overlap);
    const Vec3 capped = moment_after(m, s, {0, 0, 2000}, {0, 0, -1000}, 20000);
    EXPECT_NEAR(norm(capped), 0.4 * (4.0 / 3.0) * e_star * a * overlap * 0.5 * (ri + rj), 1e-9) << "overlap " << overlap;
  }
}

// YADE turns the moment at a wall's contact too (measured: a box-sphere MindlinPhys has kr = krot and
// maxBendPl = eta R): a sphere pressed on the low z wall and spun about x. The relative convention
// leaves walls without one.
TEST(Rolling, YadeMindlinWallsCarryTheMomentAndRelativeWallsDoNot) {
  const double e = 1e9, nu = 0.25, r = 0.05, overlap = 1e-4, kr = 500, dt = 1e-6;
  for (RollingConvention convention : {RollingConvention::yade_mindlin, RollingConvention::relative}) {
    Model m = hertz_model(e, nu);
    m.law.rolling_convention = convention;
    m.law.rolling_stiffness_nm_per_rad = kr;
    m.law.rolling_stiffness = 0.5;
    State s = manual_state(m, {r}, {{0.5, 0.5, r - overlap}}, 0, 1);
    s.rolling_friction = 0.3;
    s.angular_velocity[0] = {1, 0, 0};
    for (int k = 0; k < 10; ++k) compute_forces(m, s, false);
    if (convention == RollingConvention::relative) {
      EXPECT_TRUE(s.wall_rolling_moment_nm.empty());
      EXPECT_EQ(norm(s.torque_nm[0]), 0.0);
      continue;
    }
    ASSERT_EQ(s.wall_rolling_moment_nm.size(), 6u);
    EXPECT_NEAR(s.wall_rolling_moment_nm[4].x, -kr * 1.0 * 10 * dt, 1e-15);
    EXPECT_NEAR(s.torque_nm[0].x, -kr * 1.0 * 10 * dt, 1e-15);
    for (int w : {0, 1, 2, 3, 5}) EXPECT_EQ(norm(s.wall_rolling_moment_nm[w]), 0.0) << "wall " << w;
    // The limit eta Fn R with the wall's Hertz force (a virtual sphere of radius r: R* = r/2).
    const double fn = (4.0 / 3.0) * e / (2 * (1 - nu * nu)) * std::sqrt(0.5 * r * overlap) * overlap;
    s.angular_velocity[0] = {1e4, 0, 0};
    for (int k = 0; k < 1000; ++k) compute_forces(m, s, false);
    EXPECT_NEAR(norm(s.wall_rolling_moment_nm[4]), 0.3 * fn * r, 1e-9);
    // Lifted off the wall, the slot clears.
    s.position_m[0].z = 2 * r;
    compute_forces(m, s, false);
    EXPECT_EQ(norm(s.wall_rolling_moment_nm[4]), 0.0);
  }
}

// The three ways the engine runs rolling resistance: linear and Hertz-Mindlin relative, and YADE's
// Mindlin convention (kr 1 N m/rad suits E 1e7-1e8 Pa spheres of 5 cm).
std::vector<std::pair<const char*, Model>> rolling_models() {
  Model linear = plain_model(1e7, 0.25, 0.0);
  linear.law.rolling_stiffness = 0.5;
  Model hertz = hertz_model(1e8, 0.25);
  hertz.dt_s = 1e-5;
  hertz.law.rolling_stiffness = 0.5;
  Model yade = hertz;
  yade.law.rolling_convention = RollingConvention::yade_mindlin;
  yade.law.rolling_stiffness_nm_per_rad = 1.0;
  return {{"linear relative", linear}, {"hertz_mindlin relative", hertz}, {"hertz_mindlin yade_mindlin", yade}};
}

// Two touching spheres, one spinning, no damping: the rolling moments are equal and opposite, so
// the total angular momentum (spins and orbital) is conserved while the relative spin is resisted.
TEST(Rolling, PairConservesAngularMomentum) {
  for (const auto& [name, m] : rolling_models()) {
    const double r = 0.05;
    State s = manual_state(m, {r, r}, {{0.45, 0.5, 0.5}, {0.45 + 2 * r - 1e-4, 0.5, 0.5}}, 0, 1);
    s.rolling_friction = 0.3;
    s.friction_tan = std::tan(0.5);
    ASSERT_EQ(s.neighbors.rolling_moment_nm.size(), s.neighbors.partner.size());
    s.angular_velocity[0] = {0, 0, 20};
    auto angular_momentum = [&] {
      Vec3 l{};
      for (size_t k = 0; k < 2; ++k)
        l += (1.0 / s.inv_inertia[k]) * s.angular_velocity[k] + (1.0 / s.inv_mass[k]) * cross(s.position_m[k], s.velocity_m_s[k]);
      return l;
    };
    const Vec3 l0 = angular_momentum();
    const double spin0 = s.angular_velocity[0].z - s.angular_velocity[1].z;
    // The pair touches for a few hundred steps (it was placed overlapping and rebounds), then flies apart.
    double max_moment = 0;
    for (int k = 0; k < 4000; ++k) {
      step(m, s, false);
      max_moment = std::max(max_moment, norm(s.neighbors.rolling_moment_nm[0]));
      const Vec3 l = angular_momentum();
      ASSERT_NEAR(l.z, l0.z, 1e-9 * std::abs(l0.z)) << name << ", step " << k;
      ASSERT_NEAR(l.x, 0.0, 1e-12) << name;
      ASSERT_NEAR(l.y, 0.0, 1e-12) << name;
    }
    EXPECT_GT(max_moment, 0.0) << name;
    EXPECT_LT(std::abs(s.angular_velocity[0].z - s.angular_velocity[1].z), std::abs(spin0)) << name;
  }
}

// A gas of spinning spheres in a closed box, no damping, frictional and rolling contacts (and, in
// YADE's convention, rolling walls): springs store and plastic slips dissipate, so the kinetic
// energy (translation and spin) never rises above what the spheres started with, while the moments
// do work (the spin they started with is partly dissipated).
TEST(Rolling, EnergyStaysBoundedWithTheMomentOn) {
  for (const auto& [name, m] : rolling_models()) {
    std::vector<double> radii;
    std::vector<Vec3> pos;
    for (int x = 0; x < 4; ++x)
      for (int y = 0; y < 4; ++y)
        for (int z = 0; z < 4; ++z) radii.push_back(0.045 + 0.002 * ((x + 2 * y + 3 * z) % 5)), pos.push_back({0.07 + 0.12 * x, 0.07 + 0.12 * y, 0.07 + 0.12 * z});
    State s = manual_state(m, radii, pos, 0, 0.5);
    s.rolling_friction = 0.3;
    s.friction_tan = std::tan(0.5);
    for (size_t i = 0; i < s.size(); ++i) {
      const double a = 2.399963 * static_cast<double>(i);  // golden-angle directions
      s.velocity_m_s[i] = {0.5 * std::cos(a), 0.5 * std::sin(a), 0.3 * std::cos(1.7 * a)};
      s.angular_velocity[i] = {20 * std::sin(1.3 * a), 20 * std::cos(0.7 * a), 10 * std::sin(a)};
    }
    const double e0 = kinetic_energy_j(s);
    double e_max = 0, max_moment = 0;
    for (int k = 0; k < 30000; ++k) {
      step(m, s, false);
      if (k % 10 == 0) {
        e_max = std::max(e_max, kinetic_energy_j(s));
        for (const Vec3& mo : s.neighbors.rolling_moment_nm) max_moment = std::max(max_moment, norm(mo));
      }
    }
    if (std::getenv("DEMCAL_DEBUG")) std::printf("%s: E0 %.6g, max %.6g, end %.6g\n", name, e0, e_max, kinetic_energy_j(s));
    EXPECT_LE(e_max, e0 * (1 + 1e-9)) << name;
    EXPECT_GT(max_moment, 0.0) << name;
    EXPECT_LT(kinetic_energy_j(s), e0) << name;
  }
}

// The same dense packing (no rolling resistance while it is compacted), sheared with and without
// it: rolling resistance raises the peak friction angle, by several degrees.
TEST(Rolling, RaisesThePeakFrictionAngleOfASample) {
  std::vector<Override> o = {{"sample.particles", "300"}, {"triaxial.compaction_friction_deg", "0"},
                             {"triaxial.strain_rate_per_s", "0.02"}, {"triaxial.final_axial_strain", "0.06"},
                             {"material.rolling_stiffness", "0.5"}, {"triaxial.compaction_rolling_friction", "0"}};
  const std::string spec_path = DEMCAL_SOURCE_DIR "/experiments/jimenez/clean_ballast.toml";
  std::vector<Override> plain = o, rolling = o;
  plain.push_back({"material.rolling_friction", "0"});
  rolling.push_back({"material.rolling_friction", "0.3"});
  const TriaxialResult a = run_triaxial(load_spec(spec_path, plain), 5);
  const TriaxialResult b = run_triaxial(load_spec(spec_path, rolling), 5);
  ASSERT_TRUE(a.ok()) << a.outcome.text();
  ASSERT_TRUE(b.ok()) << b.outcome.text();
  EXPECT_EQ(a.curve.front().void_ratio, b.curve.front().void_ratio);  // one packing
  double pa = 0, pb = 0;
  for (const CurveRow& row : a.curve) pa = std::max(pa, row.phi_mob_deg);
  for (const CurveRow& row : b.curve) pb = std::max(pb, row.phi_mob_deg);
  if (std::getenv("DEMCAL_DEBUG")) std::printf("peak phi without %.2f, with rolling resistance %.2f\n", pa, pb);
  EXPECT_GT(pb, pa + 3.0);
}

// A constant spring stiffer than the time step allows is refused before the run, naming the key.
TEST(Rolling, TooStiffAConstantSpringIsRefused) {
  const std::string spec_path = DEMCAL_SOURCE_DIR "/experiments/jimenez/clean_ballast_hertz.toml";
  const TriaxialResult r = run_triaxial(
      load_spec(spec_path, {{"sample.particles", "50"}, {"material.rolling_convention", "\"yade_mindlin\""},
                            {"material.rolling_stiffness_nm_per_rad", "1e9"}, {"material.rolling_friction", "0.3"}}),
      1);
  EXPECT_FALSE(r.ok());
  EXPECT_NE(r.outcome.text().find("material.rolling_stiffness_nm_per_rad"), std::string::npos) << r.outcome.text();
  EXPECT_NE(r.outcome.text().find("set it at most"), std::string::npos) << r.outcome.text();
}
