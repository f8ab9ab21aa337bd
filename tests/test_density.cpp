// Void-ratio targeting: e(phi_iso) brackets, the solver lands on the target, and a target outside
// [e_min, e_max] fails with a reason.
#include <gtest/gtest.h>

#include <unistd.h>

#include <fmt/format.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include "density.hpp"
#include "problem.hpp"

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

// A target's own state, on the command line and in [calibration]: FILE@P@e0=E, @relative_density=DR.
TEST(TargetState, TargetsCarryTheirOwnStateAndRefuseMalformedOnes) {
  const std::string dir = ::testing::TempDir() + "demcal_state_" + std::to_string(::getpid());
  std::filesystem::create_directories(dir);
  const std::string lab = dir + "/lab.csv";
  {
    std::ofstream f(lab);
    f << "axial_strain,q_pa\n0,0\n0.01,20000\n0.02,30000\n";
  }
  const LabCurve plain = read_lab_target(lab + "@50e3");
  EXPECT_FALSE(plain.has_state());
  const LabCurve e = read_lab_target(lab + "@50e3@e0=0.62");
  EXPECT_EQ(e.confining_pa, 50e3);
  EXPECT_EQ(e.void_ratio, 0.62);
  EXPECT_LT(e.relative_density, 0);
  const LabCurve d = read_lab_target(lab + "@100e3@relative_density=0.8");
  EXPECT_EQ(d.relative_density, 0.8);
  for (const char* bad : {"@50e3@e1=0.6", "@50e3@e0=abc", "@50e3@e0=-1", "@50e3@relative_density=1.5"}) {
    try {
      read_lab_target(lab + bad);
      ADD_FAILURE() << bad;
    } catch (const SpecError& err) {
      EXPECT_NE(std::string(err.what()).find("--target"), std::string::npos) << err.what();
    }
  }
  const std::string spec = dir + "/spec.toml";
  auto write_spec = [&](const std::string& targets) {
    std::ifstream in(DEMCAL_SOURCE_DIR "/experiments/jimenez/clean_ballast.toml");
    std::ofstream out(spec);
    out << in.rdbuf() << "\n[calibration]\ntargets = [" << targets << "]\n";
  };
  write_spec("{ file = \"lab.csv\", confining_pa = 50e3, void_ratio = 0.7 }, { file = \"lab.csv\", confining_pa = 1e5, relative_density = 0.3 }");
  const CalibrationTable t = load_calibration_table(spec);
  ASSERT_EQ(t.targets.size(), 2u);
  EXPECT_EQ(t.targets[0].void_ratio, 0.7);
  EXPECT_EQ(t.targets[1].relative_density, 0.3);
  write_spec("{ file = \"lab.csv\", confining_pa = 50e3, void_ratio = 0.7, relative_density = 0.3 }");
  EXPECT_THROW(load_calibration_table(spec), SpecError);
  write_spec("{ file = \"lab.csv\", confining_pa = 50e3, e0 = 0.7 }");
  EXPECT_THROW(load_calibration_table(spec), SpecError);
  std::filesystem::remove_all(dir);
}

// Resolved before any run: the friction that reaches the target's state at its own stress, which its
// runs then compact at; a state out of reach is bad input naming the range.
TEST(TargetState, EachTargetIsCompactedToItsOwnState) {
  const std::string dir = ::testing::TempDir() + "demcal_state_run_" + std::to_string(::getpid());
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  Registry reg(dir + "/db.sqlite");
  CalibrationProblem pr;
  pr.spec_path = DEMCAL_SOURCE_DIR "/experiments/jimenez/clean_ballast.toml";
  pr.overrides = {{"sample.particles", "150"}};
  pr.parameters = {{"material.friction_deg", 20, 40, false}};
  LabCurve target;
  target.path = "lab.csv", target.confining_pa = 50e3, target.axial_strain = {0.0, 0.01}, target.q_pa = {0.0, 1e4};
  target.relative_density = 0.5;
  LabCurve unstated = target;
  unstated.relative_density = -1;
  pr.targets = {target, unstated};
  const std::vector<TargetState> states = resolve_target_states(pr, {1, 2}, 2, reg, "test");
  ASSERT_EQ(states.size(), 1u);
  const DensityResult& d = states[0].density;
  EXPECT_TRUE(states[0].by_relative_density);
  EXPECT_EQ(pr.targets[0].resolved_compaction_friction_deg, d.phi_iso_deg);
  EXPECT_TRUE(std::isnan(pr.targets[1].resolved_compaction_friction_deg));
  // The target's runs compact at that friction, and reach the state on average over the seeds.
  std::string why;
  const TriaxialSpec run_spec = target_task(pr, {30.0}, pr.targets[0], 1, "").spec;
  EXPECT_EQ(run_spec.compaction_friction_deg, d.phi_iso_deg);
  EXPECT_EQ(target_task(pr, {30.0}, pr.targets[1], 1, "").spec.compaction_friction_deg, 30.0);  // the spec's own
  const SampleStats e = void_ratio_after_compression(run_spec, run_spec.compaction_friction_deg, {1, 2}, 2, &why);
  EXPECT_EQ(e.mean, d.e_reached.mean);
  EXPECT_NE(target_states_markdown(states).find("relative density"), std::string::npos);
  // Out of reach: bad input, with the range.
  pr.targets[0].relative_density = -1, pr.targets[0].void_ratio = 3.0;
  try {
    resolve_target_states(pr, {1, 2}, 2, reg, "test");
    ADD_FAILURE() << "an unreachable state was accepted";
  } catch (const SpecError& err) {
    const std::string m = err.what();
    EXPECT_NE(m.find("outside what this spec reaches"), std::string::npos) << m;
    EXPECT_NE(m.find(fmt::format("{:.4f}", d.e_max.mean)), std::string::npos) << m;
  }
  // The compaction friction cannot be calibrated beside a target's own state.
  pr.targets[0].void_ratio = d.target_void_ratio;
  pr.parameters.push_back({"triaxial.compaction_friction_deg", 0, 40, false});
  EXPECT_THROW(resolve_target_states(pr, {1, 2}, 2, reg, "test"), SpecError);
  std::filesystem::remove_all(dir);
}
