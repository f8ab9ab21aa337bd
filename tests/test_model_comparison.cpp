// Model comparison: the interval score against hand-computed values, the ranking of variants on
// synthetic calibration and prediction folders, and refusals naming the file.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include "model_comparison.hpp"
#include "spec.hpp"
#include "helpers.hpp"

namespace fs = std::filesystem;
using namespace demcal;
using demcal::testing::fresh_dir;

namespace {
void write(const fs::path& p, const std::string& text) {
  fs::create_directories(p.parent_path());
  std::ofstream(p) << text;
}

// A calibration folder whose one summary misses the emulated value by z standard deviations.
void calibration(const fs::path& dir, double p_value, double z) {
  write(dir / "posterior.json",
        "{\"dem_runs\": 40, \"converged\": true, \"model_check\": {\"p_value\": " + std::to_string(p_value) +
            ", \"model_error\": " + (p_value < 1e-3 ? "true" : "false") +
            "}, \"summaries\": [{\"name\": \"log_q_peak\", \"observed\": " + std::to_string(10 + 0.5 * z) +
            ", \"emulated_at_map\": 10, \"emulator_sd_at_map\": 0.3, \"packing_noise_sd\": 0.4, \"likelihood_scale_factor\": 1}]}");
}

// Two held-out tests of three points; the band is the lab's q and eps_v scaled by (1 -+ half_width),
// its median shifted by bias.
void prediction(const fs::path& dir, double half_width, double bias, const std::string& second = "b.csv") {
  std::string s = "target,confining_pa,axial_strain,q_lab_pa,q05_pa,q50_pa,q95_pa,ev_lab,ev05,ev50,ev95\n";
  for (const std::string& t : {std::string("a.csv"), second})
    for (int i = 1; i <= 3; ++i) {
      const double q = 100.0 * i, ev = -0.01 * i, m = 1 + bias;
      s += t + ",50000," + std::to_string(0.01 * i) + "," + std::to_string(q) + "," + std::to_string(q * m * (1 - half_width)) + "," +
           std::to_string(q * m) + "," + std::to_string(q * m * (1 + half_width)) + "," + std::to_string(ev) + "," +
           std::to_string(ev * m * (1 + half_width)) + "," + std::to_string(ev * m) + "," + std::to_string(ev * m * (1 - half_width)) + "\n";
    }
  write(dir / "predictive.csv", s);
}
}  // namespace

TEST(ModelComparison, IntervalScoreIsTheWidthPlusTwentyTimesTheMiss) {
  EXPECT_DOUBLE_EQ(interval_score(1, 3, 2, 0.1), 2);
  EXPECT_DOUBLE_EQ(interval_score(1, 3, 0.5, 0.1), 2 + 20 * 0.5);
  EXPECT_DOUBLE_EQ(interval_score(1, 3, 4, 0.1), 2 + 20 * 1);
  EXPECT_DOUBLE_EQ(interval_score(1, 3, 4, 0.5), 2 + 4 * 1);
}

TEST(ModelComparison, ABandThatHoldsTheTestsBeatsANarrowOneThatMisses) {
  const fs::path d = fresh_dir("rank");
  calibration(d / "good_cal", 0.4, 1.0);
  prediction(d / "good_pred", 0.1, 0.0);    // holds every point
  calibration(d / "narrow_cal", 1e-5, 4.0);
  prediction(d / "narrow_pred", 0.01, 0.3);  // 30 % off, 1 % wide: misses every point
  const std::vector<VariantScore> s = compare_models({{"narrow", (d / "narrow_cal").string(), (d / "narrow_pred").string()},
                                                      {"good", (d / "good_cal").string(), (d / "good_pred").string()}});
  ASSERT_EQ(s.size(), 2u);
  EXPECT_EQ(s[0].variant.name, "good");
  EXPECT_EQ(s[0].rank, 1);
  EXPECT_DOUBLE_EQ(s[0].q_coverage, 1.0);
  EXPECT_DOUBLE_EQ(s[1].q_coverage, 0.0);
  EXPECT_DOUBLE_EQ(s[0].ev_coverage, 1.0);
  // q's score of the good band: width 0.2 q over the test's q_peak (300), mean over the points (q = 100, 200, 300).
  EXPECT_NEAR(s[0].q_score, 0.2 * (100 + 200 + 300) / 3 / 300, 1e-6);
  // The narrow band: width 0.02 x 1.3 q, its lower end (1.3 x 0.99 q) above the lab's q, the miss counted 20 times.
  const double narrow = (0.02 * 1.3 + 20 * (1.3 * 0.99 - 1)) * (100 + 200 + 300) / 3 / 300;
  EXPECT_NEAR(s[1].q_score, narrow, 1e-6);
  EXPECT_NEAR(s[1].tests[0].q_peak_error, 0.3, 1e-9);
  EXPECT_NEAR(s[1].tests[0].ev_end_error, -0.03 * 0.3, 1e-9);
  EXPECT_TRUE(s[1].model_error);
  EXPECT_NEAR(s[1].misfits[0].z, 4.0, 1e-3);
  EXPECT_NEAR(s[0].misfits[0].z, 1.0, 1e-3);
}

TEST(ModelComparison, VariantsPredictedOnOtherTestsOrMissingFilesAreRefused) {
  const fs::path d = fresh_dir("refuse");
  calibration(d / "cal", 0.4, 0.0);
  prediction(d / "pred", 0.1, 0.0);
  prediction(d / "other", 0.1, 0.0, "c.csv");
  const std::string cal = (d / "cal").string();
  try {
    compare_models({{"x", cal, (d / "pred").string()}, {"y", cal, (d / "other").string()}});
    FAIL() << "variants on other tests compared";
  } catch (const SpecError& e) {
    EXPECT_NE(std::string(e.what()).find("predicts other tests than x does"), std::string::npos) << e.what();
  }
  try {
    compare_models({{"x", cal, (d / "pred").string()}, {"y", (d / "nothing").string(), (d / "pred").string()}});
    FAIL() << "a missing posterior.json passed";
  } catch (const SpecError& e) {
    EXPECT_NE(std::string(e.what()).find("nothing/posterior.json: missing"), std::string::npos) << e.what();
  }
  write(d / "bad" / "predictive.csv", "target,confining_pa,axial_strain,q_lab_pa,q05_pa,q50_pa,q95_pa,ev_lab,ev05,ev50,ev95\na.csv,5e4,0.01,x,1,1,1,,1,1,1\n");
  try {
    compare_models({{"x", cal, (d / "pred").string()}, {"y", cal, (d / "bad").string()}});
    FAIL() << "a malformed predictive.csv passed";
  } catch (const SpecError& e) {
    EXPECT_NE(std::string(e.what()).find("bad/predictive.csv:2: expected a number, got 'x'"), std::string::npos) << e.what();
  }
  EXPECT_THROW(compare_models({{"x", cal, (d / "pred").string()}}), SpecError);
  EXPECT_THROW(parse_model_variant("x=only_one_dir"), SpecError);
  EXPECT_EQ(parse_model_variant("hertz=a/cal,b/pred").prediction_dir, "b/pred");
}
