// The emulators of a calibration over conditions, kept in emulators.json: read back, they predict bit
// for bit as before; they recover a known function of (parameters, conditions); each target is read at
// its own conditions (extrapolation marked, a missing state refused); a malformed file is refused naming it.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include "condition_emulator.hpp"
#include "spec.hpp"
#include "helpers.hpp"

namespace fs = std::filesystem;
using namespace demcal;
using demcal::testing::fresh_dir;

namespace {
// Known summaries over (u, x1, x2): log q_peak and log E50 of a made-up material.
double known(size_t kind, const std::vector<double>& z) {
  return kind == 0 ? 1 + 2 * z[0] + 0.5 * z[1] - z[2] : 3 - z[0] + 0.8 * z[1] * z[1];
}

ConditionEmulator made_up_emulator() {
  ConditionEmulator e;
  e.conditions.names = {"confining_pa", "void_ratio"};
  e.conditions.lower = {50e3, 0.7}, e.conditions.upper = {400e3, 1.0}, e.conditions.log_scale = {true, false};
  e.parameters = {{"material.friction_deg", 15, 40, false}};
  e.summaries = {"log_q_peak", "log_E50"};
  const std::vector<std::vector<double>> z = maximin_lhs(40, 3, 11);
  for (size_t k = 0; k < 2; ++k) {
    std::vector<double> y, nugget(z.size(), 1e-4);
    for (const auto& p : z) y.push_back(known(k, p));
    e.emulators.push_back(GaussianProcess::fit(z, y, nugget));
    e.noise_variance.push_back(1e-4);
  }
  for (int i = 0; i < 200; ++i) e.draws.push_back({0.45 + 0.1 * (i + 0.5) / 200});
  return e;
}

LabCurve lab_at(double confining_pa, double void_ratio) {
  LabCurve t;
  t.path = "lab.csv", t.confining_pa = confining_pa, t.void_ratio = void_ratio;
  t.axial_strain = {0, 0.01, 0.02, 0.05}, t.q_pa = {0, 1e5, 1.5e5, 1.4e5};
  return t;
}
}  // namespace

TEST(ConditionEmulator, ReadBackItPredictsBitForBitAndRecoversTheKnownFunction) {
  const ConditionEmulator e = made_up_emulator();
  const fs::path d = fresh_dir("roundtrip");
  std::ofstream(d / "emulators.json") << condition_emulator_json(e);
  const ConditionEmulator back = read_condition_emulator(d.string());
  EXPECT_EQ(back.path, (d / "emulators.json").string());
  ASSERT_EQ(back.summaries, e.summaries);
  EXPECT_EQ(back.conditions.names, e.conditions.names);
  for (const std::vector<double>& x : {std::vector<double>{0.5, 0.5}, {0.1, 0.9}, {1.2, 0.3}}) {
    const ConditionPrediction a = predict_conditions(e, x, 7), b = predict_conditions(back, x, 7);
    for (size_t k = 0; k < 2; ++k) {
      EXPECT_EQ(a.q05[k], b.q05[k]);
      EXPECT_EQ(a.q50[k], b.q50[k]);
      EXPECT_EQ(a.q95[k], b.q95[k]);
    }
  }
  // Inside the box the median is the known value at the draws' centre, the interval about it.
  const ConditionPrediction p = predict_conditions(e, {0.5, 0.5}, 7);
  for (size_t k = 0; k < 2; ++k) {
    const double truth = known(k, {0.5, 0.5, 0.5});
    EXPECT_NEAR(p.q50[k], truth, 0.02) << k;
    EXPECT_LT(p.q05[k], truth);
    EXPECT_GT(p.q95[k], truth);
  }
}

TEST(ConditionEmulator, EachTargetIsReadAtItsOwnConditions) {
  const ConditionEmulator e = made_up_emulator();
  const std::vector<double> x = target_unit_conditions(e, lab_at(100e3, 0.85));
  ASSERT_EQ(x.size(), 2u);
  EXPECT_NEAR(x[0], std::log(2.0) / std::log(8.0), 1e-12);
  EXPECT_NEAR(x[1], 0.5, 1e-12);
  try {
    target_unit_conditions(e, lab_at(100e3, -1));
    FAIL() << "a target without the void ratio the emulators take was read";
  } catch (const SpecError& err) {
    EXPECT_NE(std::string(err.what()).find("@e0="), std::string::npos) << err.what();
  }
  LabCurve with_ev = lab_at(100e3, 0.85);
  with_ev.volumetric_strain = {0, 0.001, 0.0, -0.01};
  EXPECT_THROW(target_unit_conditions(e, with_ev), SpecError);  // its summaries are not the emulators'

  // Two targets, one outside the calibrated stresses; DEM check runs counted where finite.
  const std::vector<std::vector<double>> dem = {{1.75, 2.9, 1.0, 1.0}, {NAN, NAN, 100.0, 2.0}};
  const auto rows = emulated_targets(e, {lab_at(141e3, 0.85), lab_at(800e3, 0.85)}, dem, 3);
  ASSERT_EQ(rows.size(), 2u);
  EXPECT_FALSE(rows[0].extrapolated);
  EXPECT_TRUE(rows[1].extrapolated);
  EXPECT_EQ(rows[0].conditions, (std::vector<double>{141e3, 0.85}));
  EXPECT_EQ(rows[0].summaries[0].dem_runs, 1);  // the second run failed there
  EXPECT_EQ(rows[1].summaries[0].dem_runs, 2);
  EXPECT_EQ(rows[1].summaries[0].dem_inside, 0);  // 1.0 and 100 both far from the emulated log q_peak
  EXPECT_DOUBLE_EQ(rows[0].summaries[0].lab, std::log(1.5e5));
  const std::string csv = emulated_csv(e, {lab_at(141e3, 0.85), lab_at(800e3, 0.85)}, rows);
  EXPECT_EQ(csv.substr(0, csv.find('\n')), "target,confining_pa,void_ratio,extrapolated,summary,lab,q05,q50,q95,lab_inside,dem_runs,dem_inside");
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 5);
}

TEST(ConditionEmulator, AMalformedFileIsRefusedNamingIt) {
  const fs::path d = fresh_dir("bad");
  EXPECT_TRUE(read_condition_emulator(d.string()).summaries.empty());  // none: a plain calibration
  std::ofstream(d / "emulators.json") << "{\"format\": \"demcal condition emulators 1\", \"conditions\": [";
  try {
    read_condition_emulator(d.string());
    FAIL() << "a truncated file was read";
  } catch (const SpecError& err) {
    EXPECT_NE(std::string(err.what()).find((d / "emulators.json").string()), std::string::npos) << err.what();
  }
  std::string text = condition_emulator_json(made_up_emulator());
  text.replace(text.find("emulators 1"), 11, "emulators 9");
  std::ofstream(d / "emulators.json") << text;
  EXPECT_THROW(read_condition_emulator(d.string()), SpecError);
}
