// Breakable asperities on clumps: templates mark them and find their hosts; samples bond
// every asperity to its host member; a free bonded clump keeps its momenta and its shape; a hanging
// asperity carries its weight on the bond, or breaks and falls when the bond is too weak; in a
// triaxial test weak bonds break and strong ones do not.
#include <gtest/gtest.h>

#include "heap.hpp"

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>

#include "clump_template.hpp"
#include "helpers.hpp"
#include "triaxial.hpp"

using namespace demcal;
using namespace demcal::testing;

namespace {
const std::string kShapes = DEMCAL_SOURCE_DIR "/experiments/shapes";
ClumpTemplate tetra(int asperities) {
  return find_clump_template("mcdowell_tetra10_a" + std::to_string(asperities), kShapes);
}

std::string write_template(const std::string& name, const std::string& rows) {
  const std::string path = (std::filesystem::temp_directory_path() / ("demcal_test_" + name + ".csv")).string();
  std::ofstream(path) << "x_m,y_m,z_m,radius_m,asperity\n" << rows;
  return path;
}

std::string template_error(const std::string& path) {
  try {
    read_clump_template(path);
  } catch (const SpecError& e) {
    return e.what();
  }
  return "";
}

BondLaw bond_law(double strength_pa) {
  BondLaw b;
  b.normal_stiffness_pa_m = 1e12;
  b.shear_stiffness_pa_m = 1e12;
  b.normal_strength_pa = strength_pa;
  b.shear_strength_pa = strength_pa;
  b.radius_factor = 1.0;
  return b;
}
}  // namespace

TEST(Asperities, TemplatesMarkAsperitiesAndTheirHosts) {
  for (int n : {1, 3, 6, 8}) {
    const ClumpTemplate t = tetra(n);
    EXPECT_EQ(asperity_count(t), static_cast<size_t>(n));
    EXPECT_EQ(core_spheres(t).radius_m.size(), 10u);
    for (size_t k = 0; k < t.radius_m.size(); ++k) {
      if (!is_asperity(t, k)) continue;
      const size_t h = static_cast<size_t>(t.asperity_host[k]);
      EXPECT_FALSE(is_asperity(t, h));
      EXPECT_NEAR(norm(t.centre_m[k] - t.centre_m[h]), t.radius_m[k] + t.radius_m[h], 1e-9);  // touching
      EXPECT_DOUBLE_EQ(t.radius_m[k], 0.001);
    }
    EXPECT_NEAR(asperity_volume_m3(t), n * 4.0 / 3.0 * kPi * 1e-9, 1e-18);
  }
  // The rigid body's mass properties leave the asperities out.
  const ClumpMassProperties with = union_mass_properties(tetra(8));
  const ClumpMassProperties core = union_mass_properties(find_clump_template("mcdowell_tetra10", kShapes));
  EXPECT_EQ(with.volume_m3, core.volume_m3);
  EXPECT_EQ(with.principal_inertia_m5[2], core.principal_inertia_m5[2]);
}

TEST(Asperities, BadTemplatesNameTheLine) {
  const std::string core = "0,0,0,0.01,0\n0.015,0,0,0.01,0\n";
  EXPECT_NE(template_error(write_template("apart", core + "0,0,0.05,0.002,1\n")).find(":4: the asperity must touch"), std::string::npos);
  EXPECT_NE(template_error(write_template("flag", core + "0,0,0.012,0.002,2\n")).find(":4: column 'asperity'"), std::string::npos);
  EXPECT_NE(template_error(write_template("all", "0,0,0,0.01,1\n")).find("needs a core"), std::string::npos);
  // Touching its host but buried in the other core sphere.
  EXPECT_NE(template_error(write_template("buried", core + "0.012,0,0,0.002,1\n")).find("overlaps"), std::string::npos);
  EXPECT_EQ(template_error(write_template("good", core + "0,0,0.012,0.002,1\n")), "");
}

// Every asperity becomes a free sphere bonded to its host member, touching it; the grain's volume
// (core union plus asperities) is the cloud sphere's.
TEST(Asperities, SampleBondsEveryAsperityToItsHost) {
  Model m = plain_model();
  m.bond = bond_law(1e7);
  const ClumpTemplate t = tetra(8);
  Rng sizes(3, RngStream::sizes), cloud_rng(3, RngStream::cloud), orient(3, RngStream::shuffle);
  SizeDistribution d;
  d.diameter_m = 0.011;
  const auto radii = sample_radii(d, 20, sizes);
  const State s = make_clump_state(m, random_cloud(radii, 0.05, cloud_rng), t, union_mass_properties(t), orient);
  ASSERT_EQ(s.bonds.size(), 160u);
  EXPECT_EQ(s.size(), 20u * 18u);
  double mass = 0, sphere_volume = 0;
  for (double r : radii) sphere_volume += 4.0 / 3.0 * kPi * r * r * r;
  for (size_t k = 0; k < s.clumps.size(); ++k) mass += 1.0 / s.clumps.inv_mass[k];
  for (size_t b = 0; b < s.bonds.size(); ++b) {
    const uint32_t h = s.bonds.host[b], a = s.bonds.asperity[b];
    EXPECT_GE(s.clump_of[h], 0);
    EXPECT_EQ(s.clump_of[a], -1);
    EXPECT_NEAR(norm(s.position_m[a] - s.position_m[h]), s.radius_m[a] + s.radius_m[h], 1e-12);
    mass += 1.0 / s.inv_mass[a];
  }
  EXPECT_NEAR(s.solid_volume_m3, sphere_volume, 1e-12 * sphere_volume);
  // Clumps' masses come from the voxel union: equal to density x volume within its quadrature error.
  EXPECT_NEAR(mass, m.density_kg_m3 * sphere_volume, 2e-4 * mass);
  EXPECT_EQ(s.bonds.broken, 0);
}

// Undamped, away from everything, a moving and spinning clump with 8 bonded asperities keeps its
// linear and angular momentum (bond forces and moments are internal), holds its asperities against
// the centrifugal pull, breaks none, and keeps its kinetic energy.
TEST(Asperities, FreeBondedClumpKeepsMomentaAndAsperities) {
  Model m = plain_model(1e8, 1.0, 0.0);
  m.bond = bond_law(1e9);
  Cloud cloud;
  cloud.radius_m = {0.0055};
  cloud.centre_m = {{0.05, 0.05, 0.05}};
  cloud.box_m = {0.1, 0.1, 0.1};
  const ClumpTemplate t = tetra(8);
  Rng rng(5, RngStream::shuffle);
  State s = make_clump_state(m, cloud, t, union_mass_properties(t), rng);
  m.dt_s = 0.5 * std::min(critical_time_step(m.law, s.radius_m, m.density_kg_m3), bond_time_step(m, s));
  s.clumps.velocity_m_s[0] = {0.05, -0.02, 0.01};
  // Spinning at 20 rad/s about a body axis: every sphere, asperities too, starts with the rigid motion.
  RigidRotation& rot = s.clumps.rotation[0];
  rot.momentum_body = {0.6 * 20 * rot.inertia.x, 0, 0.8 * 20 * rot.inertia.z};
  const Vec3 w = rot.angular_velocity_world();
  for (size_t i = 0; i < s.size(); ++i) {
    s.velocity_m_s[i] = s.clumps.velocity_m_s[0] + cross(w, s.position_m[i] - s.clumps.position_m[0]);
    s.angular_velocity[i] = w;
  }
  const Vec3 p0 = total_momentum(s), l0 = total_angular_momentum(s);
  const double e0 = kinetic_energy_j(s);
  for (int k = 0; k < 20000; ++k) step(m, s, false);
  EXPECT_EQ(s.bonds.broken, 0);
  const double p_scale = norm(p0);
  EXPECT_NEAR(norm(total_momentum(s) - p0), 0.0, 1e-12 * p_scale);
  EXPECT_NEAR(norm(total_angular_momentum(s) - l0), 0.0, 1e-6 * norm(l0));
  EXPECT_NEAR(kinetic_energy_j(s), e0, 1e-6 * e0);
  for (size_t b = 0; b < s.bonds.size(); ++b) {
    const uint32_t h = s.bonds.host[b], a = s.bonds.asperity[b];
    EXPECT_NEAR(norm(s.position_m[a] - s.position_m[h]), s.radius_m[a] + s.radius_m[h], 1e-6 * s.radius_m[a]);
  }
  EXPECT_GT(s.clumps.position_m[0].x, 0.05 + 0.9 * 0.05 * 20000 * m.dt_s);  // it moved
}

namespace {
// A clump held in place (zero inverse mass, no rotation) with one asperity bonded to a host sphere.
State held_clump(const Model& m) {
  ClumpTemplate t;
  t.centre_m = {{-0.01, 0, 0}, {0.01, 0, 0}, {0.01, 0, -0.013}};
  t.radius_m = {0.01, 0.01, 0.003};
  t.asperity_host = {-1, -1, 1};
  Cloud cloud;
  cloud.radius_m = {0.02};
  cloud.centre_m = {{0.1, 0.1, 0.1}};
  cloud.box_m = {0.2, 0.2, 0.2};
  Rng rng(1, RngStream::shuffle);
  State s = make_clump_state(m, cloud, t, union_mass_properties(t), rng);
  s.clumps.inv_mass[0] = 0.0;
  s.clumps.rotation[0].inertia = {1e30, 1e30, 1e30};
  return s;
}
}  // namespace

// Gravity along the line from host to asperity: the asperity's weight is carried by the bond in
// tension (the contact acts in compression only), so settled, the bond's normal force is m g and it
// carries no moment. A bond whose strength is below m g / A breaks and the asperity falls away.
TEST(Asperities, HangingAsperityIsHeldByItsBondOrFalls) {
  Model m = plain_model(1e8, 1.0, 0.3);
  m.bond = bond_law(1.0);
  const State probe = held_clump(m);
  ASSERT_EQ(probe.bonds.size(), 1u);
  const uint32_t a = probe.bonds.asperity[0], h = probe.bonds.host[0];
  const Vec3 down = (1.0 / norm(probe.position_m[a] - probe.position_m[h])) * (probe.position_m[a] - probe.position_m[h]);
  m.gravity_m_s2 = 9.81 * down;
  const double weight = 9.81 / probe.inv_mass[a];
  const double area = kPi * std::pow(probe.radius_m[a], 2);
  for (double ratio : {3.0, 0.8}) {  // strength over the weight's stress
    m.bond = bond_law(ratio * weight / area);
    State s = held_clump(m);
    m.dt_s = 0.3 * std::min(critical_time_step(m.law, s.radius_m, m.density_kg_m3), bond_time_step(m, s));
    const Vec3 start = s.position_m[a];
    for (int k = 0; k < 40000; ++k) step(m, s, false);
    if (ratio > 1) {
      EXPECT_EQ(s.bonds.broken, 0);
      EXPECT_NEAR(s.bonds.state[0].normal_force_n, weight, 1e-3 * weight);
      EXPECT_NEAR(norm(s.bonds.state[0].bending_moment_nm), 0.0, 1e-6 * weight * s.radius_m[a]);
      EXPECT_NEAR(norm(s.bonds.state[0].shear_force_n), 0.0, 1e-6 * weight);
    } else {
      EXPECT_EQ(s.bonds.broken, 1);
      // Falling away from its host, freely (Cundall damping scales free fall to (1 - 0.3) g).
      const double fallen = dot(s.position_m[a] - start, down);
      EXPECT_GT(norm(s.position_m[a] - s.position_m[h]) - s.bonds.rest_distance_m[0], 0.9 * fallen);
      EXPECT_GT(fallen, 0.25 * s.radius_m[a]);
      EXPECT_NEAR(dot(s.velocity_m_s[a], down), 0.7 * 9.81 * s.time_s, 0.05 * 0.7 * 9.81 * s.time_s);
      EXPECT_EQ(s.bonds.state[0].normal_force_n, 0.0);  // a broken bond carries nothing
    }
  }
}

namespace {
const std::string kMcDowell = DEMCAL_SOURCE_DIR "/experiments/mcdowell/scaled_ballast.toml";
std::vector<Override> small_mcdowell(double strength_pa) {
  return {{"sample.particles", "60"}, {"triaxial.final_axial_strain", "0.03"}, {"sample.initial_solid_fraction", "0.2"},
          {"bonds.normal_strength_pa", std::to_string(strength_pa)}, {"bonds.shear_strength_pa", std::to_string(strength_pa)},
          {"triaxial.confining_pa", "200e3"}};
}
}  // namespace

// At 200 kPa, asperity bonds of 1e7 Pa break, and more of them as shearing goes on; bonds of 5e9 Pa
// never break. The curve records the broken fraction.
TEST(Asperities, WeakBondsBreakInATriaxialTestStrongOnesDoNot) {
  const TriaxialResult weak = run_triaxial(load_spec(kMcDowell, small_mcdowell(1e7)), 2);
  const TriaxialResult strong = run_triaxial(load_spec(kMcDowell, small_mcdowell(5e9)), 2);
  ASSERT_TRUE(weak.ok()) << weak.outcome.text();
  ASSERT_TRUE(strong.ok()) << strong.outcome.text();
  if (std::getenv("DEMCAL_DEBUG"))
    std::printf("broken: weak %.3f -> %.3f, strong %.3f\n", weak.curve.front().broken_bond_fraction,
                weak.curve.back().broken_bond_fraction, strong.curve.back().broken_bond_fraction);
  EXPECT_EQ(strong.curve.back().broken_bond_fraction, 0.0);
  EXPECT_GT(weak.curve.back().broken_bond_fraction, 0.05);
  EXPECT_GT(weak.curve.back().broken_bond_fraction, weak.curve.front().broken_bond_fraction);
  for (size_t k = 1; k < weak.curve.size(); ++k)
    EXPECT_GE(weak.curve[k].broken_bond_fraction, weak.curve[k - 1].broken_bond_fraction);
}

TEST(Asperities, SpecErrorsNameTheKey) {
  const std::string spheres = DEMCAL_SOURCE_DIR "/experiments/jimenez/clean_ballast.toml";
  auto message = [](const std::string& path, std::vector<Override> o) {
    try {
      load_spec(path, o);
    } catch (const SpecError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_NE(message(spheres, {{"bonds.normal_strength_pa", "1e6"}}).find("[bonds]"), std::string::npos);
  EXPECT_NE(message(spheres, {{"sample.clump_placement", "\"insert\""}}).find("sample.clump_placement"), std::string::npos);
  EXPECT_NE(message(kMcDowell, {{"sample.clump_placement", "\"drop\""}}).find("sample.clump_placement"), std::string::npos);
  EXPECT_NE(message(kMcDowell, {{"bonds.normal_strength_pa", "-1"}}).find("bonds.normal_strength_pa"), std::string::npos);
  EXPECT_NE(message(kMcDowell, {{"bonds.radius_factor", "1.5"}}).find("bonds.radius_factor"), std::string::npos);
  EXPECT_NE(message(kMcDowell, {{"bonds.strength", "1"}}).find("unknown key"), std::string::npos);
  // Sphere specs keep their canonical text: nothing about bonds or placement is added to it.
  const TriaxialSpec s = load_spec(spheres);
  EXPECT_EQ(s.canonical_toml.find("bonds"), std::string::npos);
  EXPECT_EQ(s.canonical_toml.find("clump_placement"), std::string::npos);
  // A calibrated strength is an ordinary numeric key; the shear strength follows the normal one.
  EXPECT_EQ(spec_key_kind("bonds.normal_strength_pa"), "number");
  const TriaxialSpec c = load_spec(kMcDowell, {{"bonds.normal_strength_pa", "2e6"}});
  EXPECT_EQ(c.bonds.normal_strength_pa, 2e6);
}

// Bonds far stiffer than the contacts would make a run that cannot finish: the shipped 8-asperity
// template in the clean-ballast spec (0.1 m grains, E = 15 MPa, McDowell & Li's bond stiffness
// for 13 mm grains) is refused before any step, naming the keys; McDowell & Li's own spec is not.
TEST(Asperities, BondsTooStiffForTheContactsAreRefusedUpFront) {
  const std::string ballast = DEMCAL_SOURCE_DIR "/experiments/jimenez/clean_ballast.toml";
  const std::vector<Override> a8 = {{"sample.shape", "\"clump\""}, {"sample.clump_template", "\"mcdowell_tetra10_a8\""},
                                    {"sample.particles", "60"}};
  Model model;
  try {
    prepare_sample(load_spec(ballast, a8), 1, model);
    ADD_FAILURE() << "the stiff bonds were not refused";
  } catch (const SampleError& e) {
    EXPECT_NE(std::string(e.what()).find("bonds.normal_stiffness_pa_m"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("material.young_pa"), std::string::npos) << e.what();
  }
  const TriaxialResult r = run_triaxial(load_spec(ballast, a8), 1);
  EXPECT_EQ(r.outcome.status, RunStatus::bad_input) << r.outcome.text();
  const HeapResult h = run_heap(load_spec(ballast, a8), default_heap_options(), 1);  // every protocol builds through the check
  EXPECT_EQ(h.outcome.status, RunStatus::bad_input);
  EXPECT_NE(h.outcome.reason.find("bonds.normal_stiffness_pa_m"), std::string::npos) << h.outcome.text();
  // McDowell & Li's spec passes, and so does the a8 ballast once the bonds are as soft as the message asks.
  const TriaxialSpec mcdowell = load_spec(kMcDowell, small_mcdowell(5e7));
  State s = prepare_sample(mcdowell, 1, model);
  const double ratio = build_model(mcdowell, s.radius_m).dt_s / model.dt_s;
  if (std::getenv("DEMCAL_DEBUG")) std::printf("McDowell & Li: bonds cut the time step %.2f times\n", ratio);
  EXPECT_GT(ratio, 1.0);
  EXPECT_LE(ratio, kMaxBondTimeStepRatio);
  std::vector<Override> softer = a8;
  softer.push_back({"bonds.normal_stiffness_pa_m", "4e10"});
  EXPECT_NO_THROW(prepare_sample(load_spec(ballast, softer), 1, model));
}
