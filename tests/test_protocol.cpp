// The triaxial protocol on small samples: compression reaches sigma3, shearing gives a sensible
// peak, the same spec and seed give a bit-identical curve, a blow-up is reported as failed.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>

#include "curve_metrics.hpp"
#include "shear_box.hpp"
#include "spec.hpp"
#include "triaxial.hpp"

using namespace demcal;

namespace {
// The Jimenez spec at a size and strain that run in seconds.
TriaxialSpec small_spec(long particles, double final_strain, std::vector<Override> extra = {}) {
  std::vector<Override> o = {{"sample.particles", std::to_string(particles)},
                             {"triaxial.final_axial_strain", std::to_string(final_strain)},
                             {"triaxial.strain_rate_per_s", "0.02"}};
  o.insert(o.end(), extra.begin(), extra.end());
  return load_spec(DEMCAL_SOURCE_DIR "/experiments/jimenez/clean_ballast.toml", o);
}
}  // namespace

TEST(Protocol, IsotropicCompressionReachesConfiningOnAllWalls) {
  TriaxialSpec spec = small_spec(300, 0.01);
  Model model;
  State s = prepare_sample(spec, 11, model);
  const double e_cloud = void_ratio(s);
  ASSERT_EQ(compress_isotropically(spec, model, s), "");
  for (int k = 0; k < 6; ++k) EXPECT_NEAR(s.walls.stress_pa(k), spec.confining_pa, 0.01 * spec.confining_pa) << "wall " << k;
  EXPECT_LT(unbalanced_force_ratio(s), spec.stability_criterion);
  EXPECT_LT(void_ratio(s), e_cloud);
  // Random packings of spheres lie between random close (e ~ 0.56) and very loose (e ~ 1.0).
  EXPECT_GT(void_ratio(s), 0.5);
  EXPECT_LT(void_ratio(s), 1.0);
}

// A 1:2 prism (a 300 x 600 mm cylinder's aspect, Ngo et al.): the cloud fills it, a slow servo
// keeps the aspect through isotropic compression, a fast one (the default 1 m/s compacts these
// 0.1 m grains dynamically) is warned of, and a cube's spec keeps its canonical text (its run keys).
TEST(Protocol, ATallCellKeepsItsAspectUnderASlowCompression) {
  EXPECT_EQ(small_spec(300, 0.01).canonical_toml.find("height_ratio"), std::string::npos);
  TriaxialSpec spec = small_spec(300, 0.002, {{"sample.height_ratio", "2"}, {"servo.max_wall_speed_m_s", "0.3"}});
  EXPECT_NE(spec.canonical_toml.find("height_ratio = 2"), std::string::npos);
  Model model;
  State s = prepare_sample(spec, 11, model);
  EXPECT_DOUBLE_EQ(s.walls.length(2) / s.walls.length(0), 2.0);
  EXPECT_DOUBLE_EQ(s.walls.length(1), s.walls.length(0));
  for (size_t i = 0; i < s.size(); ++i)
    for (int a = 0; a < 3; ++a) {
      EXPECT_GE(s.position_m[i][a] - s.radius_m[i], s.walls.position_m[2 * a]);
      EXPECT_LE(s.position_m[i][a] + s.radius_m[i], s.walls.position_m[2 * a + 1]);
    }
  ASSERT_EQ(compress_isotropically(spec, model, s), "");
  for (int k = 0; k < 6; ++k) EXPECT_NEAR(s.walls.stress_pa(k), spec.confining_pa, 0.01 * spec.confining_pa) << "wall " << k;
  EXPECT_NEAR(s.walls.length(2) / s.walls.length(0), 2.0, 0.1);
  EXPECT_NEAR(s.walls.length(1) / s.walls.length(0), 1.0, 0.05);
  auto aspect_warnings = [](const TriaxialResult& r) {
    int n = 0;
    for (const std::string& w : r.warnings) n += w.find("sample.height_ratio") != std::string::npos;
    return n;
  };
  const TriaxialResult slow = run_triaxial(spec, 11);
  ASSERT_EQ(slow.outcome.status, RunStatus::ok) << slow.outcome.reason;
  EXPECT_EQ(aspect_warnings(slow), 0);
  const TriaxialResult fast = run_triaxial(small_spec(300, 0.002, {{"sample.height_ratio", "2"}}), 11);
  ASSERT_EQ(fast.outcome.status, RunStatus::ok) << fast.outcome.reason;
  EXPECT_EQ(aspect_warnings(fast), 1);
  // The shear box and the heap build their own boxes: a height ratio there is refused, by name.
  const TriaxialSpec tall_sand = small_spec(300, 0.01, {{"sample.height_ratio", "2"}, {"sample.diameter_m", "0.004"}});
  const ShearBoxResult box = run_shear_box(tall_sand, default_shear_box_options(), 1);
  EXPECT_EQ(box.outcome.status, RunStatus::bad_input);
  EXPECT_NE(box.outcome.reason.find("sample.height_ratio"), std::string::npos) << box.outcome.reason;
}

TEST(Protocol, ShortTriaxialGivesSensiblePeak) {
  TriaxialSpec spec = small_spec(400, 0.08);
  TriaxialResult r = run_triaxial(spec, 5);
  ASSERT_TRUE(r.ok()) << r.outcome.text();
  CurveMetrics m = curve_metrics(r.curve);
  EXPECT_GT(m.q_peak_pa, 0.0);
  // Spheres with 30 degree contact friction: a macroscopic peak angle well above zero and
  // below the contact angle (loose-to-medium random packings give about 18-25 degrees).
  EXPECT_GT(m.phi_peak_deg, 10.0);
  EXPECT_LT(m.phi_peak_deg, 30.0);
  // Lateral walls stay at sigma3 while shearing.
  for (const CurveRow& row : r.curve) EXPECT_NEAR(row.sigma3_pa, spec.confining_pa, 0.05 * spec.confining_pa);
  EXPECT_NEAR(r.curve.back().axial_strain, 0.08, 0.002);
  EXPECT_TRUE(m.fit.ok) << m.fit.message;
}

TEST(Protocol, SameSpecAndSeedGiveBitIdenticalCurves) {
  TriaxialSpec spec = small_spec(200, 0.02);
  TriaxialResult a = run_triaxial(spec, 42), b = run_triaxial(spec, 42), c = run_triaxial(spec, 43);
  ASSERT_TRUE(a.ok() && b.ok() && c.ok());
  ASSERT_EQ(a.curve.size(), b.curve.size());
  EXPECT_EQ(std::memcmp(a.curve.data(), b.curve.data(), a.curve.size() * sizeof(CurveRow)), 0);
  EXPECT_EQ(a.compression_steps, b.compression_steps);
  EXPECT_NE(a.e0, c.e0);  // another seed is another packing
}

TEST(Protocol, BlowUpIsReportedAsFailed) {
  // A time step 40 times the stable one makes the contacts explode.
  TriaxialSpec spec = small_spec(200, 0.02, {{"material.damping", "0.0"}});
  spec.timestep_factor = 20.0;  // beyond the schema's range on purpose: only a test can ask this
  TriaxialResult r = run_triaxial(spec, 1);
  EXPECT_FALSE(r.ok());
  EXPECT_EQ(r.outcome.status, RunStatus::failed) << r.outcome.text();
  EXPECT_TRUE(r.curve.empty());
}

TEST(Protocol, CompressionThatCannotConvergeFails) {
  TriaxialSpec spec = small_spec(200, 0.02, {{"triaxial.max_compression_steps", "400"}});
  TriaxialResult r = run_triaxial(spec, 1);
  EXPECT_FALSE(r.ok());
  EXPECT_NE(r.outcome.reason.find("did not converge"), std::string::npos) << r.outcome.text();
}

TEST(Protocol, BinaryMixtureHoldsTheMassFraction) {
  TriaxialSpec spec = load_spec(DEMCAL_SOURCE_DIR "/experiments/kumara/gravel_sand_30.toml");
  Model model;
  State s = prepare_sample(spec, 3, model);
  double fine = 0, total = 0;
  const double cut = 0.5 * (spec.sizes.fine_diameter_m * (1 + spec.sizes.fine_spread) +
                            spec.sizes.diameter_m * (1 - spec.sizes.spread)) / 2;
  for (double r : s.radius_m) {
    const double v = r * r * r;
    total += v;
    if (r < cut) fine += v;
  }
  EXPECT_NEAR(fine / total, spec.sizes.fine_mass_fraction, 0.03);
}

// TARGETS.md a.8' 1 on Kumara's sphere mixtures, 0 to 100 % sand: gap-graded (no grain between the
// classes), the stone count of a.3's formula N (1 - x)/((1 - x) + x r^3) (equal spreads cancel),
// and the sand's mass fraction within 2 points (the grains' own sizes are random).
TEST(Protocol, KumaraMixturesFromGravelToSand) {
  for (double x : {0.0, 0.15, 0.3, 0.5, 0.7, 1.0}) {
    const TriaxialSpec spec = load_spec(DEMCAL_SOURCE_DIR "/experiments/kumara/spheres.toml",
                                        {{"sample.fine_mass_fraction", std::to_string(x)}});
    Model model;
    const State s = prepare_sample(spec, 5, model);
    const double n = static_cast<double>(spec.particles);
    const double r3 = std::pow(spec.sizes.diameter_m / spec.sizes.fine_diameter_m, 3);
    const double fine_max = 0.5 * spec.sizes.fine_diameter_m * (1 + spec.sizes.fine_spread);
    const double coarse_min = 0.5 * spec.sizes.diameter_m * (1 - spec.sizes.spread);
    double fine = 0, total = 0;
    long stones = 0;
    for (double r : s.radius_m) {
      EXPECT_TRUE(r <= fine_max || r >= coarse_min) << "x = " << x << ": a grain of radius " << r << " between the classes";
      const double v = r * r * r;
      total += v;
      if (r <= fine_max) fine += v; else ++stones;
    }
    EXPECT_NEAR(static_cast<double>(stones), std::round(n * (1 - x) / ((1 - x) + x * r3)), 1.0) << "x = " << x;
    EXPECT_NEAR(fine / total, x, 0.02) << "x = " << x;
  }
}
