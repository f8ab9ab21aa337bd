// Rolling resistance (contact_rolling.hpp): the elastic rolling spring, its plastic limit, free
// twisting, angular momentum conservation, and the higher strength it gives a sample.
#include <gtest/gtest.h>

#include "contact_rolling.hpp"
#include "helpers.hpp"
#include "triaxial.hpp"

using namespace demcal;
using namespace demcal::testing;

namespace {
ContactLaw rolling_law() {
  ContactLaw law;
  law.young_pa = 1e7;
  law.stiffness_ratio = 0.25;
  law.rolling_stiffness = 0.5;
  return law;
}
}  // namespace

// kr = alpha ks R1 R2 = 0.5 * (0.25 * 2 E R1 R2 / (R1 + R2)) * R1 R2 = 156.25 N m/rad for E = 1e7 Pa,
// R = 0.05 m; below the limit the moment is -kr times the relative bending rotation.
TEST(Rolling, ElasticMomentIsStiffnessTimesRelativeRotation) {
  const ContactLaw law = rolling_law();
  EXPECT_NEAR(pair_rolling_stiffness(law, 0.05, 0.05), 156.25, 1e-9);
  Vec3 m{};
  const double dt = 1e-5;
  for (int k = 0; k < 10; ++k) update_rolling_moment(law, 0.5, dt, 0.05, 0.05, {1, 0, 0}, 100.0, {0, 1, 0}, {0, -1, 0}, m);
  // Relative rotation 2 rad/s x 1e-4 s about y.
  EXPECT_NEAR(m.y, -156.25 * 2e-4, 1e-12);
  EXPECT_EQ(m.x, 0.0);
  EXPECT_EQ(m.z, 0.0);
}

// Past the limit the moment stays at eta Fn min(R1, R2), opposing the relative rotation.
TEST(Rolling, MomentIsCappedAtEtaTimesNormalForceTimesRadius) {
  const ContactLaw law = rolling_law();
  Vec3 m{};
  const Vec3 wi{0, 3, 4};
  for (int k = 0; k < 20000; ++k) update_rolling_moment(law, 0.4, 1e-5, 0.05, 0.08, {1, 0, 0}, 100.0, wi, {}, m);
  EXPECT_NEAR(norm(m), 0.4 * 100.0 * 0.05, 1e-12);
  EXPECT_NEAR(dot(m, wi) / (norm(m) * norm(wi)), -1.0, 1e-12);
  // No normal force, no moment.
  update_rolling_moment(law, 0.4, 1e-5, 0.05, 0.08, {1, 0, 0}, 0.0, wi, {}, m);
  EXPECT_EQ(norm(m), 0.0);
}

TEST(Rolling, TwistingAboutTheNormalIsFree) {
  const ContactLaw law = rolling_law();
  Vec3 m{};
  for (int k = 0; k < 1000; ++k) update_rolling_moment(law, 0.4, 1e-5, 0.05, 0.05, {1, 0, 0}, 100.0, {7, 0, 0}, {-2, 0, 0}, m);
  EXPECT_EQ(norm(m), 0.0);
}

// Two touching spheres, one spinning, no damping: the rolling moments are equal and opposite, so
// the total angular momentum (spins and orbital) is conserved while the relative spin is resisted.
TEST(Rolling, PairConservesAngularMomentum) {
  Model m = plain_model(1e7, 0.25, 0.0);
  m.law.rolling_stiffness = 0.5;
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
  // The pair touches for about 500 steps (it was placed overlapping and rebounds), then flies apart.
  double max_moment = 0;
  for (int k = 0; k < 2000; ++k) {
    step(m, s, false);
    max_moment = std::max(max_moment, norm(s.neighbors.rolling_moment_nm[0]));
    const Vec3 l = angular_momentum();
    ASSERT_NEAR(l.z, l0.z, 1e-9 * std::abs(l0.z)) << "step " << k;
    ASSERT_NEAR(l.x, 0.0, 1e-12);
    ASSERT_NEAR(l.y, 0.0, 1e-12);
  }
  EXPECT_GT(max_moment, 0.0);
  EXPECT_LT(std::abs(s.angular_velocity[0].z - s.angular_velocity[1].z), std::abs(spin0));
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
