// Spheres of two materials (engine/model.hpp ExtraMaterial): pair and wall stiffnesses, friction,
// the single-material limit, and YADE's own numbers for the same pairs (bench/yade/two_materials.py
// wrote experiments/jimenez/reference/yade_two_materials.csv; the expected values below are written from
// the series-spring and Hertz forms, not from the code).
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <map>
#include <sstream>

#include "contact_hertz_mindlin.hpp"
#include "contact_linear.hpp"
#include "helpers.hpp"

using namespace demcal;
using namespace demcal::testing;

namespace {

// Class 0 is the Model's material; class 1 the extra one. Sphere k of the state is of class[k].
Model two_material_model(ContactLawKind kind, double e0, double e1, double ratio0, double ratio1, double phi1_deg) {
  Model m = plain_model(e0, ratio0);
  m.law.kind = kind;
  ContactLaw fine = m.law;
  fine.young_pa = e1;
  fine.stiffness_ratio = ratio1;
  fine.poisson_ratio = ratio1;
  if (kind == ContactLawKind::hertz_mindlin) m.law.poisson_ratio = ratio0, m.dt_s = 1e-6;
  m.extra_materials = {ExtraMaterial{fine, std::tan(phi1_deg * kPi / 180.0)}};
  return m;
}

State pair_state(const Model& m, double r1, double r2, double overlap, std::vector<uint8_t> classes) {
  State s = manual_state(m, {r1, r2}, {{0.5, 0.5, 0.5}, {0.5 + r1 + r2 - overlap, 0.5, 0.5}}, 0, 1);
  s.material_class = std::move(classes);
  return s;
}

double overlap_of(const State& s) { return s.radius_m[0] + s.radius_m[1] - (s.position_m[1].x - s.position_m[0].x); }

// Two springs in series: 1/k = 1/k1 + 1/k2, each grain's own half-spring 2 E R (times the ratio for ks).
double series(double k1, double k2) { return 1.0 / (1.0 / k1 + 1.0 / k2); }

// A class-0 sphere of r1 and a class-1 sphere of r2 at overlap 1e-4, j sliding along +y at
// `speed` for one force stage (friction 30 degrees against the fines' 10: no slip in one step).
struct SlidingPair {
  Model model;
  State state;
};
SlidingPair sliding_pair(ContactLawKind kind, double e0, double e1, double v0, double v1, double r1, double r2, double speed) {
  SlidingPair p{two_material_model(kind, e0, e1, v0, v1, 10.0), {}};
  p.state = pair_state(p.model, r1, r2, 1e-4, {0, 1});
  p.state.friction_tan = std::tan(30.0 * kPi / 180.0);
  p.state.velocity_m_s[1] = {0, speed, 0};
  compute_forces(p.model, p.state, true);
  return p;
}

}  // namespace

TEST(Materials, LinearPairOfTwoMaterialsIsTwoSpringsInSeries) {
  const double e0 = 15e6, e1 = 3e6, v0 = 0.25, v1 = 0.5, r1 = 0.05, r2 = 0.01, speed = 0.01;
  const auto [m, s] = sliding_pair(ContactLawKind::linear, e0, e1, v0, v1, r1, r2, speed);
  const double kn = series(2 * e0 * r1, 2 * e1 * r2), ks = series(2 * e0 * r1 * v0, 2 * e1 * r2 * v1);
  const double fn = kn * overlap_of(s);
  EXPECT_NEAR(s.force_n[1].x, fn, 1e-12 * fn);
  EXPECT_NEAR(s.force_n[0].x, -fn, 1e-12 * fn);  // momentum: equal and opposite
  EXPECT_NEAR(s.force_n[0].y, ks * speed * m.dt_s, 1e-12 * ks * speed * m.dt_s);
  EXPECT_EQ(s.stats.contacts_pp, 1);
}

TEST(Materials, PairTakesTheSmallerFrictionAngle) {
  Model m = two_material_model(ContactLawKind::linear, 15e6, 3e6, 0.5, 0.5, 10.0);
  State s = pair_state(m, 0.05, 0.01, 1e-4, {0, 1});
  s.friction_tan = std::tan(30.0 * kPi / 180.0);
  s.velocity_m_s[1] = {0, 0.05, 0};
  for (int k = 0; k < 50000; ++k) compute_forces(m, s, false);
  const double fn = s.force_n[1].x;
  EXPECT_NEAR(s.force_n[0].y, fn * std::tan(10.0 * kPi / 180.0), 1e-9 * fn);  // the fines' 10, not 30
  // Class 0's friction switched below the fines' (the protocol's switch): the pair follows it.
  s.friction_tan = std::tan(5.0 * kPi / 180.0);
  compute_forces(m, s, false);
  EXPECT_NEAR(s.force_n[0].y, fn * std::tan(5.0 * kPi / 180.0), 1e-9 * fn);
}

TEST(Materials, PairOfTheExtraMaterialUsesItsOwnModulus) {
  const double e1 = 3e6, r1 = 0.01, r2 = 0.008;
  Model m = two_material_model(ContactLawKind::linear, 15e6, e1, 0.25, 0.25, 10.0);
  State s = pair_state(m, r1, r2, 5e-5, {1, 1});
  compute_forces(m, s, true);
  const double kn = series(2 * e1 * r1, 2 * e1 * r2);
  EXPECT_NEAR(s.force_n[1].x, kn * overlap_of(s), 1e-12 * kn * overlap_of(s));
}

TEST(Materials, WallMeetsAnExtraMaterialSphereAtItsOwnModulus) {
  for (ContactLawKind kind : {ContactLawKind::linear, ContactLawKind::hertz_mindlin}) {
    const double e1 = 3e6, r = 0.01, overlap = 1e-4, nu = 0.3;
    Model m = two_material_model(kind, 15e6, e1, 0.25, nu, 10.0);
    State s = manual_state(m, {r, 0.05}, {{r - overlap, 0.5, 0.5}, {0.5, 0.5, 0.5}}, 0, 1);
    s.material_class = {1, 0};
    compute_forces(m, s, true);
    if (kind == ContactLawKind::linear) {
      EXPECT_NEAR(s.walls.contact_stiffness[0], e1 * r, 1e-9 * e1 * r);
      EXPECT_NEAR(s.walls.force_n[0], e1 * r * overlap, 1e-9 * e1 * r * overlap);
    } else {  // a virtual sphere of the same radius and material: R* = r/2, E* = E/(2(1 - nu^2))
      const double es = e1 / (2 * (1 - nu * nu));
      EXPECT_NEAR(s.walls.force_n[0], 4.0 / 3.0 * es * std::sqrt(0.5 * r) * std::pow(overlap, 1.5), 1e-9 * s.walls.force_n[0]);
    }
  }
}

TEST(Materials, HertzMindlinPairOfTwoMaterialsMixesTheModuli) {
  const double e0 = 1e9, e1 = 1e8, nu0 = 0.2, nu1 = 0.35, r1 = 0.05, r2 = 0.01, speed = 0.01;
  const auto [m, s] = sliding_pair(ContactLawKind::hertz_mindlin, e0, e1, nu0, nu1, r1, r2, speed);
  // Johnson: 1/E* = (1 - nu1^2)/E1 + (1 - nu2^2)/E2, and Mindlin's 1/G* = (2 - nu1)/G1 + (2 - nu2)/G2.
  const double es = 1.0 / ((1 - nu0 * nu0) / e0 + (1 - nu1 * nu1) / e1);
  const double gs = 1.0 / ((2 - nu0) / (e0 / (2 * (1 + nu0))) + (2 - nu1) / (e1 / (2 * (1 + nu1))));
  const double d = overlap_of(s), r_star = r1 * r2 / (r1 + r2);
  const double fn = 4.0 / 3.0 * es * std::sqrt(r_star) * std::pow(d, 1.5);
  const double ks = 8.0 * gs * std::sqrt(r_star * d);
  EXPECT_NEAR(s.force_n[1].x, fn, 1e-12 * fn);
  EXPECT_NEAR(s.force_n[0].y, ks * speed * m.dt_s, 1e-12 * ks * speed * m.dt_s);
}

// With the extra material equal to class 0's, the mixed formulas are the single-material ones to
// rounding: the classes change no force beyond it.
TEST(Materials, EqualMaterialsGiveTheSingleMaterialForces) {
  for (ContactLawKind kind : {ContactLawKind::linear, ContactLawKind::hertz_mindlin}) {
    Model one = plain_model(15e6, 0.3);
    one.law.kind = kind;
    one.law.poisson_ratio = 0.3;
    Model two = one;
    two.extra_materials = {ExtraMaterial{one.law, std::tan(25.0 * kPi / 180.0)}};
    for (std::vector<uint8_t> classes : {std::vector<uint8_t>{0, 1}, std::vector<uint8_t>{1, 1}}) {
      State a = pair_state(one, 0.05, 0.02, 1e-4, {}), b = pair_state(two, 0.05, 0.02, 1e-4, classes);
      a.friction_tan = b.friction_tan = std::tan(25.0 * kPi / 180.0);
      a.velocity_m_s[1] = b.velocity_m_s[1] = {0.001, 0.02, -0.01};
      for (int k = 0; k < 100; ++k) compute_forces(one, a, false), compute_forces(two, b, false);
      for (int c = 0; c < 3; ++c) {
        EXPECT_NEAR(b.force_n[0][c], a.force_n[0][c], 1e-13 * norm(a.force_n[0]));
        EXPECT_NEAR(b.torque_nm[1][c], a.torque_nm[1][c], 1e-13 * norm(a.torque_nm[1]) + 1e-300);
      }
    }
  }
}

// YADE 2023.02's (Debian 12) Ip2_FrictMat_FrictMat_FrictPhys and Ip2_FrictMat_FrictMat_MindlinPhys on the same
// pairs: kn, ks (at the overlap), tan(phi) and the normal force, as YADE computed them.
TEST(Materials, PairsMatchYadesIp2Functors) {
  std::ifstream in(DEMCAL_SOURCE_DIR "/experiments/jimenez/reference/yade_two_materials.csv");
  ASSERT_TRUE(in) << "experiments/jimenez/reference/yade_two_materials.csv missing";
  std::string line;
  std::getline(in, line);
  ASSERT_EQ(line, "law,e1_pa,v1,phi1_deg,r1_m,e2_pa,v2,phi2_deg,r2_m,overlap_m,kn_n_m,ks_n_m,tan_phi,fn_n");
  int cases = 0;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream row(line);
    std::string law, cell;
    std::getline(row, law, ',');
    std::vector<double> v;
    while (std::getline(row, cell, ',')) v.push_back(std::stod(cell));
    ASSERT_EQ(v.size(), 13u) << line;
    const double e1 = v[0], v1 = v[1], phi1 = v[2], r1 = v[3], e2 = v[4], v2 = v[5], phi2 = v[6], r2 = v[7];
    const double overlap = v[8], kn_yade = v[9], ks_yade = v[10], tan_yade = v[11], fn_yade = v[12];
    const ContactLawKind kind = law == "linear" ? ContactLawKind::linear : ContactLawKind::hertz_mindlin;
    Model m = two_material_model(kind, e1, e2, v1, v2, phi2);
    // Far from the walls, at the origin, so that the overlap carries no rounding of 0.5 m positions.
    State s = manual_state(m, {r1, r2}, {{0, 0, 0}, {r1 + r2 - overlap, 0, 0}}, -1, 1);
    s.material_class = {0, 1};
    s.friction_tan = std::tan(phi1 * kPi / 180.0);
    s.velocity_m_s[1] = {0, 1e-3, 0};
    compute_forces(m, s, false);
    const double d = overlap_of(s);
    // demcal's kn: Fn / overlap (linear), dFn/dd = 1.5 Fn / d (Hertz, YADE's kn = 3/2 kno sqrt(d)).
    const double fn = s.force_n[1].x;
    const double kn = kind == ContactLawKind::linear ? fn / d : 1.5 * fn / d;
    const double ks = s.force_n[0].y / (1e-3 * m.dt_s);
    EXPECT_NEAR(kn, kn_yade, 1e-9 * kn_yade) << line;
    EXPECT_NEAR(ks, ks_yade, 1e-9 * ks_yade) << line;
    EXPECT_NEAR(fn, fn_yade, 1e-9 * fn_yade) << line;
    // The friction the engine applies: one increment far past the Coulomb cap leaves |Fs| = Fn tan(phi).
    s.neighbors.shear_force_n.assign(s.neighbors.shear_force_n.size(), Vec3{});
    s.velocity_m_s[1] = {0, 1e9, 0};
    compute_forces(m, s, false);
    EXPECT_NEAR(std::abs(s.force_n[0].y) / fn, tan_yade, 1e-12) << line;
    ++cases;
  }
  EXPECT_GE(cases, 6);
}
