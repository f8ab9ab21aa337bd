// The Hertz-Mindlin law (contact_hertz_mindlin.hpp) against its analytic formulas: Hertz normal
// force, Mindlin tangential stiffness, the Coulomb limit, wall contact, energy over an elastic
// collision, the Rayleigh time step, and the spec's law selection.
#include <gtest/gtest.h>

#include <cmath>

#include "contact_hertz_mindlin.hpp"
#include "helpers.hpp"
#include "triaxial.hpp"

using namespace demcal;
using namespace demcal::testing;

namespace {

// E* and G* for two grains of one material, written from Johnson's Contact Mechanics (not from the code).
double e_star(double e, double nu) { return 1.0 / (2.0 * (1.0 - nu * nu) / e); }
double g_star(double e, double nu) {
  const double g = e / (2.0 * (1.0 + nu));
  return 1.0 / (2.0 * (2.0 - nu) / g);
}

}  // namespace

TEST(HertzMindlin, NormalForceIsHertzian) {
  const double e = 1e9, nu = 0.3, r1 = 0.05, r2 = 0.03, overlap = 2e-4;
  Model m = hertz_model(e, nu);
  State s = manual_state(m, {r1, r2}, {{0.5, 0.5, 0.5}, {0.5 + r1 + r2 - overlap, 0.5, 0.5}}, 0, 1);
  compute_forces(m, s, true);
  const double r_star = r1 * r2 / (r1 + r2);
  const double fn = 4.0 / 3.0 * e_star(e, nu) * std::sqrt(r_star) * std::pow(overlap, 1.5);
  // The overlap itself comes from positions near 0.5 m: it carries their rounding (1e-16 m in 2e-4 m).
  const double overlap_used = r1 + r2 - (s.position_m[1].x - s.position_m[0].x);
  const double fn_used = 4.0 / 3.0 * e_star(e, nu) * std::sqrt(r_star) * std::pow(overlap_used, 1.5);
  EXPECT_NEAR(s.force_n[1].x, fn_used, 1e-12 * fn);
  EXPECT_NEAR(s.force_n[0].x, -fn_used, 1e-12 * fn);
  EXPECT_NEAR(fn_used, fn, 1e-11 * fn);
  EXPECT_EQ(s.force_n[0].y, 0.0);
  EXPECT_EQ(s.stats.contacts_pp, 1);
}

TEST(HertzMindlin, TangentialStiffnessIsMindlinNoSlip) {
  const double e = 1e9, nu = 0.25, r = 0.05, overlap = 1e-4, v = 0.01;
  Model m = hertz_model(e, nu);
  State s = manual_state(m, {r, r}, {{0.5, 0.5, 0.5}, {0.5 + 2 * r - overlap, 0.5, 0.5}}, 0, 1);
  s.friction_tan = std::tan(30.0 * kPi / 180.0);
  s.velocity_m_s[1] = {0, v, 0};  // j slides along +y for one step, positions held fixed
  compute_forces(m, s, false);
  const double overlap_used = 2 * r - (s.position_m[1].x - s.position_m[0].x);
  const double ks = 8.0 * g_star(e, nu) * std::sqrt(0.5 * r * overlap_used);
  EXPECT_NEAR(s.neighbors.shear_force_n[0].y, -ks * v * m.dt_s, 1e-12 * ks * v * m.dt_s);
  EXPECT_NEAR(s.force_n[0].y, ks * v * m.dt_s, 1e-12 * ks * v * m.dt_s);
  // YADE's MindlinPhys writes it as kso = 2 sqrt(4 R*) G / (2 - nu), times sqrt(overlap).
  const double g = e / (2 * (1 + nu));
  EXPECT_NEAR(ks, 2 * std::sqrt(4 * 0.5 * r) * g / (2 - nu) * std::sqrt(overlap_used), 1e-12 * ks);
}

TEST(HertzMindlin, SlidingStopsAtTheCoulombLimit) {
  const double r = 0.05, overlap = 2e-4;
  Model m = hertz_model();
  State s = manual_state(m, {r, r}, {{0.5, 0.5, 0.5}, {0.5 + 2 * r - overlap, 0.5, 0.5}}, 0, 1);
  s.friction_tan = std::tan(25.0 * kPi / 180.0);
  s.velocity_m_s[1] = {0, 0.05, 0};
  for (int k = 0; k < 20000; ++k) compute_forces(m, s, false);
  const double fn = -s.force_n[0].x;
  EXPECT_GT(fn, 0.0);
  EXPECT_NEAR(s.force_n[0].y, fn * s.friction_tan, 1e-12 * fn);
  EXPECT_NEAR(s.torque_nm[0].z, (r - overlap / 2) * fn * s.friction_tan, 1e-9 * fn * r);
}

TEST(HertzMindlin, WallIsAVirtualSphereOfTheParticlesRadius) {
  const double e = 2e9, nu = 0.2, r = 0.04, overlap = 3e-4;
  Model m = hertz_model(e, nu);
  State s = manual_state(m, {r}, {{r - overlap, 0.5, 0.5}}, 0, 1);
  compute_forces(m, s, true);
  const double overlap_used = r - s.position_m[0].x;
  const double fn = 4.0 / 3.0 * e_star(e, nu) * std::sqrt(0.5 * r) * std::pow(overlap_used, 1.5);
  EXPECT_NEAR(s.walls.force_n[0], fn, 1e-12 * fn);
  EXPECT_NEAR(s.force_n[0].x, fn, 1e-12 * fn);
  // The servo's stiffness is the tangent dFn/d(overlap) = 3/2 Fn / overlap (YADE's kn).
  EXPECT_NEAR(s.walls.contact_stiffness[0], 1.5 * fn / overlap_used, 1e-12 * fn / overlap_used);
  EXPECT_EQ(s.walls.force_n[1], 0.0);
  EXPECT_EQ(s.stats.contacts_pw, 1);
}

// Head-on collision without damping or friction: Hertz's force is conservative and starts from
// zero at first touch, so leapfrog returns the kinetic energy to O(dt^2).
TEST(HertzMindlin, UndampedCollisionReturnsItsKineticEnergy) {
  Model m = hertz_model(1e9, 0.25);
  const double r = 0.05, v = 0.1;
  State s = manual_state(m, {r, r}, {{0.4, 0.5, 0.5}, {0.5 + 1e-4, 0.5, 0.5}}, -10, 10);
  // Hertz's collision time 2.87 (m*^2 / (R* E*^2 v))^(1/5); a thousandth of it per step.
  const double m_star = 0.5 / s.inv_mass[0];
  const double t_c = 2.87 * std::pow(m_star * m_star / (0.5 * r * std::pow(e_star(1e9, 0.25), 2) * 2 * v), 0.2);
  m.dt_s = t_c / 1000;
  s.velocity_m_s[0] = {v, 0, 0};
  s.velocity_m_s[1] = {-v, 0, 0};
  const double e_before = kinetic_energy_j(s);
  bool touched = false;
  long steps_in_contact = 0;
  for (int k = 0; k < 10000000; ++k) {
    step(m, s, true);
    if (s.stats.contacts_pp > 0) touched = true, ++steps_in_contact;
    if (touched && s.stats.contacts_pp == 0) break;
  }
  EXPECT_TRUE(touched);
  EXPECT_NEAR(steps_in_contact, 1000, 20);  // the step count follows Hertz's collision time
  EXPECT_LT(s.velocity_m_s[0].x, 0.0);
  EXPECT_LT(std::abs(kinetic_energy_j(s) - e_before) / e_before, 1e-6);
}

TEST(HertzMindlin, TimeStepIsRayleighs) {
  const double e = 1e9, nu = 0.25, rho = 2600, r = 0.04;
  const double g = e / (2 * (1 + nu));
  const double expected = kPi * r * std::sqrt(rho / g) / (0.1631 * nu + 0.8766);
  ContactLaw law;
  law.kind = ContactLawKind::hertz_mindlin;
  law.young_pa = e, law.poisson_ratio = nu;
  EXPECT_NEAR(critical_time_step(law, {0.05, r, 0.06}, rho), expected, 1e-15 * expected);
  law.kind = ContactLawKind::linear;
  EXPECT_DOUBLE_EQ(critical_time_step(law, {0.05, r, 0.06}, rho), r * std::sqrt(rho / e));
}

namespace {
const std::string kHertz = DEMCAL_SOURCE_DIR "/experiments/jimenez/clean_ballast_hertz.toml";
const std::string kLinear = DEMCAL_SOURCE_DIR "/experiments/jimenez/clean_ballast.toml";
std::string spec_error(const std::string& path, std::vector<Override> o) {
  try {
    load_spec(path, o);
  } catch (const SpecError& e) {
    return e.what();
  }
  return "";
}
}  // namespace

TEST(HertzMindlin, SpecSelectsTheLawAndRefusesKeysItDoesNotRead) {
  const TriaxialSpec spec = load_spec(kHertz);
  EXPECT_EQ(spec.contact_law, ContactLawKind::hertz_mindlin);
  EXPECT_EQ(spec.material.poisson_ratio, 0.25);
  EXPECT_EQ(spec.canonical_toml.find("stiffness_ratio"), std::string::npos);
  // Linear specs keep their canonical text (and run keys): no poisson_ratio in it.
  EXPECT_EQ(load_spec(kLinear).canonical_toml.find("poisson_ratio"), std::string::npos);
  EXPECT_NE(spec_error(kLinear, {{"material.law", "\"hertz\""}}).find("expected one of \"linear\", \"hertz_mindlin\""),
            std::string::npos);
  EXPECT_NE(spec_error(kLinear, {{"material.poisson_ratio", "0.3"}}).find("material.poisson_ratio"), std::string::npos);
  EXPECT_NE(spec_error(kHertz, {{"material.stiffness_ratio", "0.3"}}).find("does not read it"), std::string::npos);
  // Rolling resistance in either convention; each convention refuses the other's stiffness key, and
  // a spec without them keeps its canonical text.
  const TriaxialSpec relative = load_spec(kHertz, {{"material.rolling_friction", "0.1"}, {"material.rolling_stiffness", "0.5"}});
  EXPECT_EQ(relative.rolling, RollingConvention::relative);
  EXPECT_EQ(relative.canonical_toml.find("rolling_convention"), std::string::npos);
  EXPECT_EQ(relative.canonical_toml.find("rolling_stiffness_nm_per_rad"), std::string::npos);
  EXPECT_EQ(spec.canonical_toml.find("rolling_convention"), std::string::npos);
  const TriaxialSpec yade = load_spec(kHertz, {{"material.rolling_friction", "0.1"}, {"material.rolling_convention", "\"yade_mindlin\""},
                                               {"material.rolling_stiffness_nm_per_rad", "3000"}});
  EXPECT_EQ(yade.rolling, RollingConvention::yade_mindlin);
  EXPECT_EQ(yade.rolling_stiffness_nm_per_rad, 3000);
  EXPECT_NE(yade.canonical_toml.find("yade_mindlin"), std::string::npos);
  EXPECT_EQ(yade.canonical_toml.find("rolling_stiffness ="), std::string::npos);
  EXPECT_NE(spec_error(kHertz, {{"material.rolling_stiffness_nm_per_rad", "3000"}}).find("rolling_convention is \"relative\""),
            std::string::npos);
  EXPECT_NE(spec_error(kHertz, {{"material.rolling_convention", "\"yade_mindlin\""}, {"material.rolling_stiffness", "0.5"}})
                .find("reads rolling_stiffness_nm_per_rad"),
            std::string::npos);
  EXPECT_NE(spec_error(kHertz, {{"material.rolling_convention", "\"yade\""}}).find("expected one of \"relative\", \"yade_mindlin\""),
            std::string::npos);
  EXPECT_NE(spec_error(kHertz, {{"material.rolling_convention", "\"yade_mindlin\""}, {"material.rolling_stiffness_nm_per_rad", "3000"},
                                {"material.rolling_friction", "0.3"}, {"fouling.vci", "0.1"}})
                .find("far too stiff for fines"),
            std::string::npos);
  EXPECT_NE(spec_error(kHertz, {{"material.poisson_ratio", "0.5"}}).find("[0, 0.5)"), std::string::npos);
}

// A short triaxial test: the servo brings a Hertzian sample to sigma3 and shearing starts from it.
TEST(HertzMindlin, TriaxialTestRunsOnTheServo) {
  const TriaxialSpec spec = load_spec(kHertz, {{"sample.particles", "200"}, {"triaxial.final_axial_strain", "0.02"},
                                               {"triaxial.strain_rate_per_s", "0.1"}});
  Model model;
  State s = prepare_sample(spec, 3, model);
  const double rmin = *std::min_element(s.radius_m.begin(), s.radius_m.end());
  EXPECT_DOUBLE_EQ(model.dt_s, 0.3 * rayleigh_time_step_s(rmin, 2600, 1e9, 0.25));
  const TriaxialResult r = run_triaxial(spec, 3);
  ASSERT_TRUE(r.ok()) << r.outcome.text();
  EXPECT_GT(r.e0, 0.5);
  EXPECT_LT(r.e0, 1.0);
  // At the start of shearing every lateral wall holds sigma3 within the compression tolerance.
  EXPECT_NEAR(r.curve.front().sigma3_pa, 50e3, 0.02 * 50e3);
  EXPECT_GT(r.curve.back().q_pa, 0.2 * 50e3);  // the sample carries a deviator stress
}
