// Void-ratio targeting: e(phi_iso) brackets, the solver lands on the target, and a target outside
// [e_min, e_max] fails with a reason.
#include <gtest/gtest.h>

#include <unistd.h>

#include <filesystem>

#include "density.hpp"

using namespace demcal;

namespace {
TriaxialSpec small() {
  return load_spec(DEMCAL_SOURCE_DIR "/experiments/jimenez/clean_ballast.toml", {{"sample.particles", "150"}});
}
}  // namespace

TEST(Density, FindsTheCompactionFrictionOfAHalfDenseSample) {
  DensityTarget t;
  t.relative_density = 0.5;
  const DensityResult r = target_density(small(), t, {1, 2}, 2);
  ASSERT_TRUE(r.outcome.ok()) << r.outcome.text();
  EXPECT_LT(r.e_min.mean + 0.02, r.e_max.mean);  // friction during compaction loosens the packing
  EXPECT_NEAR(r.target_void_ratio, 0.5 * (r.e_min.mean + r.e_max.mean), 1e-12);
  EXPECT_GT(r.phi_iso_deg, 0.0);
  EXPECT_LT(r.phi_iso_deg, 90.0);
  // e(phi) of a finite sample is not smooth; the solver's bracket is 0.1 degree wide, so the
  // reached void ratio is within a small fraction of the e_max - e_min span of the target.
  EXPECT_NEAR(r.e_reached.mean, r.target_void_ratio, 0.1 * (r.e_max.mean - r.e_min.mean));
  EXPECT_GT(r.compressions, 4);
}

TEST(Density, TargetOutsideTheRangeFails) {
  DensityTarget t;
  t.void_ratio = 5.0;
  const DensityResult r = target_density(small(), t, {1, 2}, 2);
  EXPECT_EQ(r.outcome.status, RunStatus::failed);
  EXPECT_EQ(r.outcome.reason.rfind("target void ratio", 0), 0u) << r.outcome.text();
}

TEST(Density, SameSeedsSameVoidRatioWhateverTheThreads) {
  std::string why;
  const SampleStats a = void_ratio_after_compression(small(), 20.0, {3, 4, 5}, 1, &why);
  const SampleStats b = void_ratio_after_compression(small(), 20.0, {3, 4, 5}, 2, &why);
  EXPECT_TRUE(why.empty()) << why;
  EXPECT_EQ(a.mean, b.mean);
  EXPECT_EQ(a.sd, b.sd);
}

// Every e(phi_iso) is a database row; a rerun reads them back, compresses nothing and lands on
// the same answer, bit for bit.
TEST(Density, EvaluationsAreDatabaseRowsAndARerunReusesThem) {
  const std::string dir = ::testing::TempDir() + "demcal_density_db_" + std::to_string(::getpid());
  std::filesystem::remove_all(dir);
  Registry reg(dir + "/db.sqlite");
  DensityTarget t;
  t.relative_density = 0.5;
  const DensityResult a = target_density(small(), t, {1, 2}, 2, 0.1, &reg, "test");
  ASSERT_TRUE(a.outcome.ok()) << a.outcome.text();
  EXPECT_EQ(a.reused, 0);
  const DensityResult b = target_density(small(), t, {1, 2}, 2, 0.1, &reg, "test");
  EXPECT_EQ(b.compressions, 0);
  EXPECT_EQ(b.reused, a.compressions);
  EXPECT_EQ(b.phi_iso_deg, a.phi_iso_deg);
  EXPECT_EQ(b.e_reached.mean, a.e_reached.mean);
  EXPECT_EQ(b.e_reached.halfwidth95, a.e_reached.halfwidth95);
  // Other seeds are another study: nothing is reused.
  const DensityResult c = target_density(small(), t, {3, 4}, 2, 0.1, &reg, "test");
  EXPECT_EQ(c.reused, 0);
  std::filesystem::remove_all(dir);
}
