// Fouling (experiments/fouling.hpp), the neighbour search by size classes, the bilayer model and
// sweep statistics: seeds/TARGETS.md b.8 checks 1-4.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <set>

#include "fouling.hpp"
#include "spec.hpp"
#include "sweep.hpp"
#include "triaxial.hpp"
#include "vec3.hpp"

using namespace demcal;

namespace {

const std::string kSpec = DEMCAL_SOURCE_DIR "/experiments/jimenez/clean_ballast.toml";

std::vector<Override> small(std::vector<Override> extra = {}) {
  std::vector<Override> o{{"sample.particles", "80"}, {"triaxial.final_axial_strain", "0.01"}};
  o.insert(o.end(), extra.begin(), extra.end());
  return o;
}

// A compressed sample of the spec, ready for fines.
struct Compressed {
  TriaxialSpec spec;
  Model model;
  State state;
};
Compressed compressed(const std::vector<Override>& overrides, uint64_t seed = 3) {
  Compressed c{load_spec(kSpec, overrides), {}, {}};
  c.state = prepare_sample(c.spec, seed, c.model);
  EXPECT_EQ(compress_isotropically(c.spec, c.model, c.state), "");
  return c;
}

bool same_curves(const std::vector<CurveRow>& a, const std::vector<CurveRow>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(CurveRow)) == 0;
}

}  // namespace

TEST(Fouling, CountAndVciRoundTripGiveThePapersNumbers) {
  // One ballast sphere of D_b in voids of e_b = 0.5625, fines at porosity 0.36 (Jimenez Fig. 1).
  const double d_b = 0.1, e_b = 0.5625, voids = e_b * kPi / 6.0 * d_b * d_b * d_b;
  EXPECT_NEAR(fines_for_vci(1.0, voids, 0.36, d_b / 100.0, 0.0), 360000.0, 1e-6);  // D_b/D_f = 100, VCI 1
  for (double vci : {0.1, 0.3, 0.7})
    EXPECT_NEAR(fines_for_vci(vci, voids, 0.36, d_b / 10.0, 0.0), 360.0 * vci, 1e-9);  // 360 VCI at D_b/D_f = 10
  // Back from the fines' volume, and from masses by the corrected Eq. 1 (e_f = n_f / (1 - n_f)).
  const double vci = 0.37, fines_solid = vci * voids * (1.0 - 0.36);
  EXPECT_NEAR(vci_of_fines(fines_solid, voids, 0.36), vci, 1e-12);
  const double rho = 2650.0, m_f = rho * fines_solid, m_b = rho * kPi / 6.0 * d_b * d_b * d_b;
  EXPECT_NEAR(vci_from_masses(0.36 / 0.64, e_b, 2.65, 2.65, m_f, m_b), vci, 1e-12);
}

TEST(Fouling, VciZeroIsTheCleanRunBitForBit) {
  const TriaxialSpec clean = load_spec(kSpec, small());
  const TriaxialSpec zero = load_spec(kSpec, small({{"fouling.vci", "0"}, {"fouling.size_ratio", "8"}}));
  EXPECT_EQ(zero.canonical_toml, clean.canonical_toml);  // the same run key: VCI 0 is the clean run
  const TriaxialResult a = run_triaxial(clean, 5), b = run_triaxial(zero, 5);
  ASSERT_TRUE(a.ok()) << a.outcome.text();
  EXPECT_TRUE(same_curves(a.curve, b.curve));
  EXPECT_EQ(b.fines, 0u);
  EXPECT_TRUE(std::isnan(b.vci));
}

TEST(Fouling, InsertionLeavesTheSkeletonAloneAndOverlapsNothing) {
  Compressed c = compressed(small({{"fouling.vci", "0.15"}}));
  const std::vector<Vec3> skeleton = c.state.position_m;
  const size_t n_b = c.state.size();
  const double voids = c.state.walls.volume() - c.state.solid_volume_m3;
  const FoulingResult f = insert_fines(c.spec, 3, c.model, c.state);
  // The count of the corrected Eq. 1 on the measured voids, to one fine.
  EXPECT_NEAR(static_cast<double>(f.fines), fines_for_vci(0.15, voids, 0.36, 0.01, 0.0), 0.5);
  EXPECT_NEAR(f.vci, 0.15, 0.15 / static_cast<double>(f.fines) + 1e-12);
  ASSERT_EQ(c.state.size(), n_b + f.fines);
  for (size_t i = 0; i < n_b; ++i) EXPECT_EQ(std::memcmp(&skeleton[i], &c.state.position_m[i], sizeof(Vec3)), 0);
  // No fine overlaps a ballast sphere or another fine, nor leaves the walls.
  const State& s = c.state;
  long overlaps = 0, outside = 0;
  for (size_t i = n_b; i < s.size(); ++i) {
    for (int a = 0; a < 3; ++a)
      outside += s.position_m[i][a] - s.radius_m[i] < s.walls.position_m[2 * a] ||
                 s.position_m[i][a] + s.radius_m[i] > s.walls.position_m[2 * a + 1];
    for (size_t j = 0; j < i; ++j) {
      const double reach = s.radius_m[i] + s.radius_m[j];
      overlaps += norm2(s.position_m[i] - s.position_m[j]) < reach * reach;
    }
  }
  EXPECT_EQ(overlaps, 0);
  EXPECT_EQ(outside, 0);
  // Unscaled fines set the time step: theirs, on the monodisperse fines' radius (0.005 m), 10 times
  // shorter than the skeleton's at its smallest radius of 0.04 m.
  EXPECT_NEAR(s.radius_m[n_b], 0.005, 1e-15);
  EXPECT_EQ(f.model.dt_s, c.spec.timestep_factor * critical_time_step(f.model.law, {s.radius_m[n_b]}, 2600.0));
  EXPECT_LT(f.model.dt_s, 0.13 * c.spec.timestep_factor * critical_time_step(f.model.law, {0.04}, 2600.0));
  // The skeleton's Model is left as it was: the fouled sample has a Model of its own.
  EXPECT_GT(c.model.dt_s, f.model.dt_s);
}

TEST(Fouling, RelaxedFouledSampleHasEveryWallAtSigma3) {
  for (const char* factor : {"1.0", "0.8"}) {
    Compressed c = compressed(small({{"fouling.vci", "0.2"}, {"fouling.density_scale", "100"},
                                     {"fouling.insertion_radius_factor", factor}, {"fouling.growth_steps", "2000"}}));
    const FoulingResult f = insert_fines(c.spec, 3, c.model, c.state);
    ASSERT_EQ(relax_fouled_sample(c.spec, f.model, c.state, f), "") << "insertion_radius_factor " << factor;
    for (int w = 0; w < 6; ++w) EXPECT_NEAR(c.state.walls.stress_pa(w), 50e3, 0.01 * 50e3) << "wall " << w;
    EXPECT_LT(unbalanced_force_ratio(c.state), c.spec.stability_criterion);
    for (size_t m = 0; m < f.fines; ++m) EXPECT_EQ(c.state.radius_m[f.first_fine + m], f.full_radius_m[m]);  // grown to full size
  }
}

TEST(Fouling, RunReportsTheAchievedVciAndFines) {
  const TriaxialSpec spec = load_spec(kSpec, small({{"fouling.vci", "0.1"}, {"fouling.density_scale", "100"}}));
  const TriaxialResult r = run_triaxial(spec, 2);
  ASSERT_TRUE(r.ok()) << r.outcome.text();
  EXPECT_GT(r.fines, 100u);
  EXPECT_NEAR(r.vci, 0.1, 1e-3);
  EXPECT_LT(r.inertial_number, 1e-3);
}

TEST(Fouling, FouledRunIsBitIdenticalOnEveryThreadCount) {
  // Growth included: its own neighbour rebuilds must not depend on the threads either.
  const TriaxialSpec spec = load_spec(kSpec, small({{"fouling.vci", "0.1"}, {"fouling.density_scale", "100"},
                                                    {"fouling.insertion_radius_factor", "0.8"}, {"fouling.growth_steps", "1000"},
                                                    {"triaxial.final_axial_strain", "0.005"}}));
  const TriaxialResult one = run_triaxial(spec, 4, {}, 1);
  ASSERT_TRUE(one.ok()) << one.outcome.text();
  for (int threads : {2}) {
    const TriaxialResult many = run_triaxial(spec, 4, {}, threads);
    EXPECT_TRUE(same_curves(one.curve, many.curve)) << threads << " threads";
    EXPECT_EQ(one.compression_steps, many.compression_steps);
  }
}

TEST(Fouling, FinesOfTheirOwnMaterialAreBitIdenticalOnEveryThreadCount) {
  // Softer, lower-friction fines than the ballast (E 15 MPa, 30 deg): every pair class is in play.
  const TriaxialSpec spec = load_spec(kSpec, small({{"fouling.vci", "0.1"}, {"fouling.density_scale", "100"},
                                                    {"fouling.young_pa", "3e6"}, {"fouling.friction_deg", "15"},
                                                    {"fouling.stiffness_ratio", "0.4"}, {"triaxial.final_axial_strain", "0.005"}}));
  const TriaxialResult one = run_triaxial(spec, 4, {}, 1);
  ASSERT_TRUE(one.ok()) << one.outcome.text();
  for (int threads : {2, 3}) {
    const TriaxialResult many = run_triaxial(spec, 4, {}, threads);
    EXPECT_TRUE(same_curves(one.curve, many.curve)) << threads << " threads";
  }
  // And the material matters: the same fines of the ballast's material give another curve.
  const TriaxialSpec same = load_spec(kSpec, small({{"fouling.vci", "0.1"}, {"fouling.density_scale", "100"},
                                                     {"triaxial.final_axial_strain", "0.005"}}));
  EXPECT_FALSE(same_curves(one.curve, run_triaxial(same, 4).curve));
}

TEST(Fouling, FinesOfTheirOwnMaterialAreClassOneWithTheirTimeStepAndMass) {
  // Fines 4 times stiffer and half as dense as the ballast: their own time step is the shorter.
  Compressed c = compressed(small({{"fouling.vci", "0.1"}, {"fouling.young_pa", "6e7"}, {"fouling.density_kg_m3", "1300"}}));
  const double skeleton_dt = c.model.dt_s;
  const size_t n_b = c.state.size();
  const FoulingResult f = insert_fines(c.spec, 3, c.model, c.state);
  EXPECT_TRUE(c.model.extra_materials.empty());
  ASSERT_EQ(f.model.extra_materials.size(), 1u);
  EXPECT_EQ(f.model.extra_materials[0].law.young_pa, 6e7);
  EXPECT_NEAR(f.model.extra_materials[0].friction_tan, std::tan(30.0 * kPi / 180.0), 1e-15);  // the ballast's, by default
  ASSERT_EQ(c.state.material_class.size(), c.state.size());
  for (size_t i = 0; i < c.state.size(); ++i) EXPECT_EQ(c.state.material_class[i], i < n_b ? 0 : 1) << i;
  double rmin = INFINITY;
  for (double r : f.full_radius_m) rmin = std::min(rmin, r);
  EXPECT_DOUBLE_EQ(f.model.dt_s, std::min(skeleton_dt, c.spec.timestep_factor * rmin * std::sqrt(1300.0 / 6e7)));
  EXPECT_LT(f.model.dt_s, skeleton_dt);
  EXPECT_EQ(c.model.dt_s, skeleton_dt);
  const double r = c.state.radius_m[n_b];
  EXPECT_NEAR(1.0 / c.state.inv_mass[n_b], 1300.0 * 4.0 / 3.0 * kPi * r * r * r, 1e-12 / c.state.inv_mass[n_b]);
  // Only a denser fine (no contact parameter changed) stays on the single-material path.
  Compressed d = compressed(small({{"fouling.vci", "0.1"}, {"fouling.density_kg_m3", "1300"}}));
  EXPECT_TRUE(insert_fines(d.spec, 3, d.model, d.state).model.extra_materials.empty());
  EXPECT_TRUE(d.state.material_class.empty());
}

TEST(Fouling, FinesMaterialKeysAreCanonicalOnlyWhenTheyDiffer) {
  const TriaxialSpec plain = load_spec(kSpec, small({{"fouling.vci", "0.1"}}));
  EXPECT_FALSE(fines_have_own_contact_material(plain));
  // The ballast's own values, given: the same run (same canonical text, same key).
  const TriaxialSpec given = load_spec(kSpec, small({{"fouling.vci", "0.1"}, {"fouling.young_pa", std::to_string(plain.material.young_pa)},
                                                     {"fouling.friction_deg", "30"}, {"fouling.stiffness_ratio", "0.25"},
                                                     {"fouling.density_kg_m3", std::to_string(plain.density_kg_m3)}}));
  EXPECT_EQ(given.canonical_toml, plain.canonical_toml);
  const TriaxialSpec soft = load_spec(kSpec, small({{"fouling.vci", "0.1"}, {"fouling.young_pa", "3e6"}}));
  EXPECT_TRUE(fines_have_own_contact_material(soft));
  EXPECT_NE(soft.canonical_toml.find("young_pa = 3000000"), std::string::npos) << soft.canonical_toml;
  // A clean sample has no fines: their material is no part of its run.
  EXPECT_EQ(load_spec(kSpec, small({{"fouling.young_pa", "3e6"}})).canonical_toml, load_spec(kSpec, small()).canonical_toml);
}

TEST(Fouling, BottomPlacementFillsTheLowestVciOfTheHeight) {
  // The bottom 30 % filled at the fines' porosity 0.65 (0.35 of those voids solid), inserted small.
  Compressed c = compressed(small({{"fouling.vci", "0.3"}, {"fouling.placement", "bottom"}, {"fouling.porosity", "0.65"},
                                   {"fouling.insertion_radius_factor", "0.7"}}));
  const FoulingResult f = insert_fines(c.spec, 3, c.model, c.state);
  const double top = c.state.walls.position_m[4] + 0.3 * c.state.walls.length(2);
  for (size_t i = f.first_fine; i < c.state.size(); ++i) EXPECT_LE(c.state.position_m[i].z + c.state.radius_m[i], top + 1e-12);
}

TEST(Fouling, BadKeysAreRefusedNamingThem) {
  auto error_of = [](std::vector<Override> o) {
    try {
      load_spec(kSpec, o);
    } catch (const SpecError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_NE(error_of({{"fouling.vci", "1.5"}}).find("fouling.vci"), std::string::npos);
  EXPECT_NE(error_of({{"fouling.vci", "-0.1"}}).find("fouling.vci"), std::string::npos);
  EXPECT_NE(error_of({{"fouling.vci", "0.1"}, {"fouling.placement", "top"}}).find("fouling.placement"), std::string::npos);
  EXPECT_NE(error_of({{"fouling.size_ratio", "0.5"}}).find("fouling.size_ratio"), std::string::npos);
  EXPECT_NE(error_of({{"fouling.colour", "1"}}).find("fouling.colour"), std::string::npos);
  // Above what direct insertion reaches: the message names the key that reaches it.
  EXPECT_NE(error_of({{"fouling.vci", "0.5"}}).find("fouling.insertion_radius_factor <="), std::string::npos);
  EXPECT_NE(error_of({{"fouling.vci", "0.95"}, {"fouling.insertion_radius_factor", "0.5"}}).find("lower fouling.vci"), std::string::npos);
  EXPECT_NE(error_of({{"fouling.vci", "0.2"}, {"fouling.placement", "bottom"}, {"fouling.insertion_radius_factor", "0.5"}})
                .find("raise fouling.porosity to at least 0.60"),
            std::string::npos);
  EXPECT_NE(error_of({{"fouling.vci", "0.1"}, {"sample.fine_diameter_m", "0.02"}, {"sample.fine_mass_fraction", "0.2"}}).find("binary mixture"),
            std::string::npos);
  // The fines' material: ranges, the key the law does not read, and rolling resistance between two materials.
  EXPECT_NE(error_of({{"fouling.vci", "0.1"}, {"fouling.young_pa", "-1"}}).find("fouling.young_pa"), std::string::npos);
  EXPECT_NE(error_of({{"fouling.vci", "0.1"}, {"fouling.friction_deg", "95"}}).find("fouling.friction_deg"), std::string::npos);
  EXPECT_NE(error_of({{"fouling.vci", "0.1"}, {"fouling.poisson_ratio", "0.3"}}).find("'fouling.poisson_ratio': set, but material.law"),
            std::string::npos);
  EXPECT_NE(error_of({{"fouling.vci", "0.1"}, {"fouling.friction_deg", "20"}, {"material.rolling_stiffness", "0.5"},
                      {"material.rolling_friction", "0.1"}})
                .find("rolling between two materials"),
            std::string::npos);
}

TEST(NeighborList, MatchesBruteForceWithFinesInTheirOwnSizeClass) {
  Compressed c = compressed(small({{"fouling.vci", "0.1"}}));
  const Model fouled = insert_fines(c.spec, 3, c.model, c.state).model;
  build_neighbors(fouled, c.state);
  const State& s = c.state;
  std::set<std::pair<uint32_t, uint32_t>> listed, expected;
  for (uint32_t i = 0; i < s.size(); ++i)
    for (uint32_t k = s.neighbors.row_start[i]; k < s.neighbors.row_start[i + 1]; ++k) listed.insert({i, s.neighbors.partner[k]});
  for (uint32_t i = 0; i < s.size(); ++i)
    for (uint32_t j = i + 1; j < s.size(); ++j) {
      const double reach = s.radius_m[i] + s.radius_m[j] + fouled.skin_m;
      if (norm2(s.position_m[i] - s.position_m[j]) < reach * reach) expected.insert({i, j});
    }
  EXPECT_EQ(listed, expected);
  long across = 0;  // pairs of a ballast sphere and a fine: found across the two size classes' grids
  for (const auto& [i, j] : expected) across += (i < 80) != (j < 80);
  EXPECT_GT(across, 100);
}

TEST(Bilayer, ModelHasThePapersProperties) {
  const double R = 3.0;
  EXPECT_DOUBLE_EQ(bilayer_ratio(0.0, R), 1.0);
  EXPECT_NEAR(bilayer_ratio(1.0, R), R, 1e-12);
  double last = 1.0, last_slope = 0.0;
  for (int k = 1; k <= 100; ++k) {
    const double v = k / 100.0, e = bilayer_ratio(v, R), slope = (e - last) / 0.01;
    EXPECT_GT(e, last);
    if (k > 1) {
      EXPECT_GT(slope, last_slope);  // convex
    }
    last = e, last_slope = slope;
  }
  // End slopes E_b (1 - 1/R) and E_b R (R - 1): their ratio is R^2.
  const double h = 1e-6;
  const double s0 = (bilayer_ratio(h, R) - 1.0) / h, s1 = (R - bilayer_ratio(1.0 - h, R)) / h;
  EXPECT_NEAR(s1 / s0, R * R, 1e-3 * R * R);
}

TEST(Bilayer, FitRecoversTheSaturatedRatioFromSyntheticData) {
  std::vector<double> vci, ratio;
  for (double v : {0.1, 0.2, 0.3, 0.4, 0.6, 0.8}) vci.push_back(v), ratio.push_back(bilayer_ratio(v, 2.5));
  const BilayerFit exact = fit_bilayer(vci, ratio);
  ASSERT_TRUE(exact.ok) << exact.message;
  EXPECT_NEAR(exact.saturated_ratio, 2.5, 1e-9);
  // With +-0.5 % scatter on every ratio: within 1 %, and the interval holds the truth.
  Rng rng(7, RngStream::cloud);
  std::vector<double> noisy;
  for (double r : ratio) noisy.push_back(r * (1.0 + 0.005 * (2.0 * rng.uniform() - 1.0)));
  const BilayerFit f = fit_bilayer(vci, noisy);
  ASSERT_TRUE(f.ok);
  EXPECT_NEAR(f.saturated_ratio, 2.5, 0.025);
  EXPECT_LT(f.ratio_lo, 2.5);
  EXPECT_GT(f.ratio_hi, 2.5);
  EXPECT_FALSE(fit_bilayer({0.0, 0.1}, {1.0, 1.1}).ok);  // one fouled point is no fit
  // Ratios above Eq. 5's bound 1/(1 - VCI) for any E_b+f are model error, not a number.
  const BilayerFit beyond = fit_bilayer({0.1, 0.3, 0.3}, {1.3, 2.5, 2.4});
  EXPECT_FALSE(beyond.ok);
  EXPECT_NE(beyond.message.find("model error"), std::string::npos);
}

TEST(Sweep, PairedRatiosAreTakenSeedBySeed) {
  const std::vector<SweepAxis> axes{{"fouling.vci", {"0", "0.2"}}, {"triaxial.confining_pa", {"5e4", "1e5"}}};
  EXPECT_EQ(sweep_point_count(axes), 4u);
  EXPECT_EQ(sweep_point_values(axes, 3), (std::vector<std::string>{"0.2", "1e5"}));
  EXPECT_EQ(sweep_reference_point(axes, 3), 2u);
  std::vector<SweepRun> runs;
  // E0 of seed s at point p: (1 + s) (1 + p): each seed's ratio to its reference is exactly 1 + p
  // (for p = 1) although the seeds' values scatter widely.
  for (size_t p = 0; p < 2; ++p)
    for (uint64_t seed = 1; seed <= 4; ++seed) {
      SweepRun r;
      r.point = p;
      r.run.seed = seed;
      r.run.scalars.E0_pa = static_cast<double>(seed) * (1.0 + static_cast<double>(p));
      runs.push_back(r);
    }
  for (const SweepPointStats& s : sweep_stats(axes, runs, true))
    if (s.quantity == "E0_pa" && s.point == 1) {
      EXPECT_EQ(s.ratio.n, 4);
      EXPECT_DOUBLE_EQ(s.ratio.mean, 2.0);
      EXPECT_DOUBLE_EQ(s.ratio.halfwidth95, 0.0);
      EXPECT_GT(s.stats.halfwidth95, 1.0);
    }
  for (const SweepPointStats& s : sweep_stats(axes, runs, false)) EXPECT_EQ(s.ratio.n, 0);
}
