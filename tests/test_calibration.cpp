// Calibration: the objective's identity check, and recovery of known parameters from a target
// that demcal made with other seeds.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "calibration.hpp"
#include "statistics.hpp"
#include "triaxial.hpp"

using namespace demcal;
namespace fs = std::filesystem;

namespace {
const std::string kSpec = DEMCAL_SOURCE_DIR "/experiments/jimenez/clean_ballast.toml";
const std::vector<Override> kSmall = {{"sample.particles", "200"}, {"triaxial.strain_rate_per_s", "0.02"}};
// The README's calibration example: 1000 spheres compacted without friction (dense), so that peak and
// dilation depend on friction and the early slope on stiffness, more than on the packing drawn.
const std::vector<Override> kDense = {{"sample.particles", "1000"}, {"triaxial.strain_rate_per_s", "0.02"},
                                      {"triaxial.compaction_friction_deg", "0"}};

// The replica-mean curve of demcal at the given friction and modulus, on lab-like strain points
// (0.25 % to 20 x step), with the volumetric strain when asked for.
LabCurve synthetic_target(double friction, double young, std::vector<uint64_t> seeds,
                          const std::vector<Override>& base = kSmall, bool with_volumetric = false) {
  std::vector<Override> o = base;
  o.push_back({"material.friction_deg", std::to_string(friction)});
  o.push_back({"material.young_pa", std::to_string(young)});
  o.push_back({"triaxial.final_axial_strain", "0.05"});
  const TriaxialSpec spec = load_spec(kSpec, o);
  LabCurve lab;
  lab.path = "synthetic";
  lab.confining_pa = spec.confining_pa;
  for (int k = 1; k <= 20; ++k) lab.axial_strain.push_back(0.0025 * k);
  lab.q_pa.assign(lab.axial_strain.size(), 0.0);
  if (with_volumetric) lab.volumetric_strain.assign(lab.axial_strain.size(), 0.0);
  for (uint64_t seed : seeds) {
    TriaxialResult r = run_triaxial(spec, seed);
    EXPECT_TRUE(r.ok()) << r.outcome.text();
    for (size_t i = 0; i < lab.axial_strain.size(); ++i) {
      // Rows are at (just past) multiples of 0.25 %: take the first row at or past each point.
      for (const CurveRow& row : r.curve)
        if (row.axial_strain >= lab.axial_strain[i] - 1e-4) {
          lab.q_pa[i] += row.q_pa / seeds.size();
          if (with_volumetric) lab.volumetric_strain[i] += row.volumetric_strain / seeds.size();
          break;
        }
    }
  }
  return lab;
}

// Friction and Young's modulus against one target, with the given replica seeds.
CalibrationProblem friction_and_modulus(const LabCurve& target, std::vector<uint64_t> seeds) {
  return {kSpec, kSmall,
          {parse_parameter("material.friction_deg:15:40"), parse_parameter("material.young_pa:1e7:1e8:log")},
          {target}, std::move(seeds)};
}

fs::path fresh(const std::string& name) {
  fs::path d = fs::temp_directory_path() / ("demcal_cal_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(d);
  return d;
}
}  // namespace

TEST(Calibration, ParameterScalesRoundTrip) {
  Parameter lin = parse_parameter("material.friction_deg:10:45");
  Parameter lg = parse_parameter("material.young_pa:5e6:2e8:log");
  EXPECT_FALSE(lin.log_scale);
  EXPECT_TRUE(lg.log_scale);
  EXPECT_NEAR(from_unit(lin, to_unit(lin, 25.0)), 25.0, 1e-12);
  EXPECT_NEAR(from_unit(lg, 0.5), std::sqrt(5e6 * 2e8), 1e-3);
  EXPECT_THROW(parse_parameter("material.friction_deg:10"), SpecError);
  EXPECT_THROW(parse_parameter("material.friction_deg:a:45"), SpecError);
}

TEST(Calibration, BadProblemsAreRejected) {
  CalibrationProblem p{kSpec, kSmall, {parse_parameter("material.frction_deg:10:45")}, {synthetic_target(30, 15e6, {})}, {1}};
  p.targets[0].q_pa.assign(p.targets[0].axial_strain.size(), 1.0);
  EXPECT_THROW(check_problem(p), SpecError);  // unknown key
  p.parameters = {parse_parameter("material.friction_deg:10:95")};
  EXPECT_THROW(check_problem(p), SpecError);  // bound outside the key's range
  p.parameters = {parse_parameter("material.friction_deg:10:45")};
  EXPECT_NO_THROW(check_problem(p));
}

// The objective is exactly zero at the target's own parameters and seeds.
TEST(Calibration, ObjectiveIsZeroAtTheTargetsOwnParametersAndSeeds) {
  const fs::path d = fresh("identity");
  Registry reg((d / "db.sqlite").string());
  const LabCurve target = synthetic_target(25, 30e6, {11, 12});
  CalibrationProblem p = friction_and_modulus(target, {11, 12});
  Objective f(p, reg, {2}, "test");
  Evaluation at_truth = f.evaluate({25, 30e6});
  EXPECT_TRUE(at_truth.feasible) << at_truth.status_text();
  EXPECT_LT(at_truth.objective, 1e-6);  // rows sit within 0.01 % strain of the points
  Evaluation off = f.evaluate({35, 30e6});
  EXPECT_GT(off.objective, 100 * at_truth.objective + 1e-3);
  fs::remove_all(d);
}

// At N = 200 to 5 % strain this recovery fails (34.9 deg / 13.5 MPa for the truth 25 deg / 30 MPa,
// measured 2026-12-14, the objective at the truth far above its minimum): sample noise lets
// friction and stiffness trade off. The dense 1000-sphere problem below passes; a loose sample
// still fails it (docs/validation/calibration-coverage.md, "Least squares").
// Parameter recovery: a target made by demcal at 25 degrees and 30 MPa from six seeds, calibrated
// with three other seeds from the box centre (27.5 degrees, 32 MPa) within 60 simulations of 1000
// spheres. About 2.5 minutes on 2 cores.
TEST(Calibration, RecoversFrictionAndModulusFromAnotherSeedsTarget) {
  const fs::path d = fresh("recovery");
  Registry reg((d / "db.sqlite").string());
  const LabCurve target = synthetic_target(25, 30e6, {101, 102, 103, 104, 105, 106}, kDense, true);
  CalibrationProblem p{kSpec, kDense,
                       {parse_parameter("material.friction_deg:15:40"), parse_parameter("material.young_pa:1e7:1e8:log")},
                       {target}, {1, 2, 3}, 6};
  check_problem(p);
  Objective f(p, reg, {2}, "test");
  CalibrationResult r = calibrate(f, p, 60);
  const Evaluation& best = r.evaluations[r.best];
  const ParameterUncertainty u = parameter_uncertainty(f, p, best.parameters);  // paid from the same budget
  if (std::getenv("DEMCAL_DEBUG")) {
    for (size_t k = 0; k < r.evaluations.size(); ++k)
      std::printf("%zu %s %g %g -> %g\n", k, r.stages[k].c_str(), r.evaluations[k].parameters[0], r.evaluations[k].parameters[1], r.evaluations[k].objective);
    std::printf("interval halfwidths %g %g (fit se %g %g, packing se %g %g)\n", u.interval_halfwidths[0], u.interval_halfwidths[1],
                u.standard_errors[0], u.standard_errors[1], u.packing_standard_errors[0], u.packing_standard_errors[1]);
    std::printf("Jacobian steps %g %g, noise shares %g %g, Gauss-Newton steps %g %g\n", u.jacobian_steps[0], u.jacobian_steps[1],
                u.jacobian_noise_shares[0], u.jacobian_noise_shares[1], u.newton_steps[0], u.newton_steps[1]);
  }
  EXPECT_LE(f.simulations_run(), 60);
  EXPECT_TRUE(r.converged) << r.status;
  EXPECT_NEAR(best.parameters[0], 25.0, 2.0) << r.status;
  EXPECT_NEAR(best.parameters[1], 30e6, 0.15 * 30e6) << r.status;
  ASSERT_TRUE(u.ok) << u.message;
  EXPECT_LE(std::abs(best.parameters[0] - 25.0), u.interval_halfwidths[0]) << "the 95 % interval misses the true friction";
  EXPECT_LE(std::abs(best.parameters[1] - 30e6), u.interval_halfwidths[1]) << "the 95 % interval misses the true modulus";
  for (size_t i = 0; i < 2; ++i) {
    EXPECT_TRUE(u.identified(i)) << u.identification[i].text();
    EXPECT_LT(u.jacobian_noise_shares[i], kJacobianNoiseShareLimit);
  }

  // Away from the minimum, at twice the true modulus, the Gauss-Newton step points back towards it,
  // further than the packing noise allows at a minimum: the modulus is "not converged" there,
  // whatever stopped a search at it.
  const ParameterUncertainty away = parameter_uncertainty(f, p, {best.parameters[0], 60e6});
  ASSERT_TRUE(away.ok) << away.message;
  if (std::getenv("DEMCAL_DEBUG"))
    std::printf("at 60 MPa: Gauss-Newton steps %g %g, half-widths %g %g, Jacobian steps %g %g, noise shares %g %g\n", away.newton_steps[0],
                away.newton_steps[1], away.interval_halfwidths[0], away.interval_halfwidths[1], away.jacobian_steps[0],
                away.jacobian_steps[1], away.jacobian_noise_shares[0], away.jacobian_noise_shares[1]);
  EXPECT_LT(away.newton_steps[1], -student_t_quantile(0.95, 2) * away.packing_standard_errors[1]);
  EXPECT_LT(std::abs(60e6 + away.newton_steps[1] - 30e6), 0.5 * 30e6);  // most of the way back
  EXPECT_EQ(away.identification[1].verdict(), Verdict::not_converged) << away.identification[1].text();
  EXPECT_EQ(away.identification[1].text().rfind("not converged: the Gauss-Newton step from the estimate, -", 0), 0u)
      << away.identification[1].text();
  fs::remove_all(d);
}

// The covariance path: finite positive standard errors in physical units and a proper correlation
// matrix, where the residuals are not zero (replica seeds other than the target's).
TEST(Calibration, StandardErrorsFromTheResidualJacobian) {
  const fs::path d = fresh("covariance");
  Registry reg((d / "db.sqlite").string());
  const LabCurve target = synthetic_target(25, 30e6, {11, 12});
  CalibrationProblem p = friction_and_modulus(target, {1, 2});
  Objective f(p, reg, {2}, "test");
  ParameterUncertainty u = parameter_uncertainty(f, p, {25, 30e6});
  ASSERT_TRUE(u.ok) << u.message;
  for (const auto* kind : {&u.standard_errors, &u.packing_standard_errors, &u.interval_halfwidths})
    for (double se : *kind) {
      EXPECT_TRUE(std::isfinite(se));
      EXPECT_GT(se, 0.0);
    }
  // The interval is t(0.975, 1) = 12.7 times the combined standard error with two replicas.
  for (size_t i = 0; i < 2; ++i)
    EXPECT_NEAR(u.interval_halfwidths[i], 12.7062 * std::hypot(u.standard_errors[i], u.packing_standard_errors[i]),
                1e-3 * u.interval_halfwidths[i]);
  EXPECT_LT(u.standard_errors[0], 25.0);  // a degree-sized error, not the width of the box
  for (int i = 0; i < 2; ++i) EXPECT_NEAR(u.correlation[i][i], 1.0, 1e-9);
  EXPECT_LE(std::abs(u.correlation[0][1]), 1.0 + 1e-9);
  EXPECT_NEAR(u.correlation[0][1], u.correlation[1][0], 1e-12);
  fs::remove_all(d);
}

// A parameter the curve cannot see is reported "not identified", never with a tight interval: the
// rolling spring does nothing while rolling_friction is 0, so its Jacobian column is exactly zero
// (Ceres' pseudo-inverse would give it a zero variance). (Friction is not asserted: at 200 spheres its
// interval spans more of the box than the rule allows; the Recovery test identifies it at 1000.)
TEST(Calibration, AParameterTheCurveCannotSeeIsNotIdentified) {
  const fs::path d = fresh("identification");
  Registry reg((d / "db.sqlite").string());
  const LabCurve target = synthetic_target(25, 30e6, {11, 12});
  CalibrationProblem p = friction_and_modulus(target, {1, 2, 3, 4, 5, 6});
  p.parameters[1] = parse_parameter("material.rolling_stiffness:0.1:1");
  check_problem(p);
  Objective f(p, reg, {2}, "test");
  const ParameterUncertainty u = parameter_uncertainty(f, p, {25, 0.5});
  ASSERT_TRUE(u.ok) << u.message;
  ASSERT_EQ(u.identification.size(), 2u);
  EXPECT_FALSE(u.identified(1));
  EXPECT_EQ(u.identification[1].verdict(), Verdict::not_identified);
  EXPECT_EQ(u.identification[1].text().rfind("not identified: across the whole box", 0), 0u) << u.identification[1].text();
  fs::remove_all(d);
}

// An estimate the box holds in is not identified: with the friction's lower bound just under the
// best point, its 95 % interval crosses the bound (the best fit may lie outside the box). The box
// reaches far up and 12 replicas narrow the interval, so that it spans less than half the box and
// this rule, not the width's, is the one that fires.
TEST(Calibration, AnIntervalCrossingTheBoxIsNotIdentified) {
  const fs::path d = fresh("bound");
  Registry reg((d / "db.sqlite").string());
  const LabCurve target = synthetic_target(25, 30e6, {11, 12});
  CalibrationProblem p = friction_and_modulus(target, {1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12});
  p.target_replicas = 2;  // the target is the mean of two runs
  p.parameters[0] = parse_parameter("material.friction_deg:24.9:89");
  Objective f(p, reg, {2}, "test");
  const ParameterUncertainty u = parameter_uncertainty(f, p, {25, 30e6});
  ASSERT_TRUE(u.ok) << u.message;
  if (std::getenv("DEMCAL_DEBUG"))
    std::printf("bound: half-width %g (fit se %g, packing se %g), step %g, share %g\n", u.interval_halfwidths[0], u.standard_errors[0],
                u.packing_standard_errors[0], u.jacobian_steps[0], u.jacobian_noise_shares[0]);
  ASSERT_GT(u.interval_halfwidths[0], 0.1);  // else the interval would not reach the bound
  EXPECT_FALSE(u.identified(0));
  EXPECT_NE(u.identification[0].text().find("crosses the box's lower bound, 24.9"), std::string::npos) << u.identification[0].text();
  fs::remove_all(d);
}

// An interval linearised where the local stage stopped short of an optimum is not reported as one.
TEST(Calibration, AnUnconvergedLocalStageLeavesNothingIdentified) {
  ParameterUncertainty u;
  u.identification.resize(2);
  CalibrationResult r;
  r.converged = true;
  mark_unconverged(r, u);
  EXPECT_TRUE(u.identified(0) && u.identified(1));
  r.converged = false;
  r.local_stop = "simulation budget reached";
  mark_unconverged(r, u);
  for (size_t i = 0; i < 2; ++i) {
    EXPECT_FALSE(u.identified(i));
    EXPECT_EQ(u.identification[i].text().rfind("not identified: the local stage did not converge (simulation budget reached)", 0), 0u)
        << u.identification[i].text();
  }
}

TEST(Calibration, IntegerAndUnknownKeysAreNotParameters) {
  CalibrationProblem p{kSpec, kSmall, {parse_parameter("triaxial.check_interval_steps:100:300")}, {synthetic_target(30, 15e6, {})}, {1}};
  p.targets[0].q_pa.assign(p.targets[0].axial_strain.size(), 1.0);
  EXPECT_THROW(check_problem(p), SpecError);
  p.parameters = {parse_parameter("material.nothing:1:2")};
  EXPECT_THROW(check_problem(p), SpecError);
}

// Several confining stresses are fitted jointly: the objective is the sum over targets.
TEST(Calibration, JointObjectiveIsTheSumOverTargets) {
  const fs::path d = fresh("joint");
  Registry reg((d / "db.sqlite").string());
  LabCurve a = synthetic_target(25, 30e6, {11});
  LabCurve b = a;
  b.confining_pa = 100e3;  // same points, read as a test at twice the confining stress
  for (double& q : b.q_pa) q *= 2;
  const std::vector<Parameter> params = {parse_parameter("material.friction_deg:15:40")};
  CalibrationProblem pa{kSpec, kSmall, params, {a}, {1}}, pb{kSpec, kSmall, params, {b}, {1}},
      pab{kSpec, kSmall, params, {a, b}, {1}};
  Objective fa(pa, reg, {2}, "test"), fb(pb, reg, {2}, "test"), fab(pab, reg, {2}, "test");
  const double ea = fa.evaluate({28}).objective, eb = fb.evaluate({28}).objective;
  const Evaluation eab = fab.evaluate({28});
  EXPECT_GT(ea, 0.0);
  EXPECT_GT(eb, 0.0);
  EXPECT_DOUBLE_EQ(eab.objective, ea + eb);
  EXPECT_EQ(eab.residuals.size(), 2 * a.axial_strain.size());
  EXPECT_EQ(eab.cached, 2);  // both runs were stored by the single-target objectives
  fs::remove_all(d);
}

// A point whose simulations fail is infeasible: a large finite penalty, no crash, and the
// optimiser carries on.
TEST(Calibration, FailedSimulationsAreAnInfeasiblePoint) {
  const fs::path d = fresh("infeasible");
  Registry reg((d / "db.sqlite").string());
  std::vector<Override> o = kSmall;
  o.push_back({"triaxial.max_compression_steps", "2000"});
  LabCurve target = synthetic_target(25, 30e6, {11});
  // A stability criterion this strict cannot be met in 2000 steps: every run fails in compression.
  CalibrationProblem p{kSpec, o, {parse_parameter("triaxial.stability_criterion:1e-9:1e-8:log")}, {target}, {1}};
  check_problem(p);
  Objective f(p, reg, {2}, "test");
  const Evaluation e = f.evaluate({3e-9});
  EXPECT_FALSE(e.feasible);
  EXPECT_EQ(e.status_text().rfind("infeasible: failed: isotropic compression did not converge", 0), 0u) << e.status_text();
  EXPECT_EQ(e.objective, kInfeasiblePenalty);
  // 5 simulations: 4 evaluations, one kept for the uncertainty; the global stage spends its first
  // sweep (the centre and two points), and with no feasible point the local stage has nowhere to start.
  CalibrationResult r = calibrate(f, p, 5);
  EXPECT_EQ(r.evaluations.size(), 3u);
  for (const Evaluation& ev : r.evaluations) EXPECT_EQ(ev.objective, kInfeasiblePenalty);
  EXPECT_NE(r.status.find("local: skipped, every point of the global stage was infeasible"), std::string::npos) << r.status;
  // Each evaluation is a database row with its status.
  const std::vector<EvaluationRow> rows = reg.evaluations(f.study_id());
  ASSERT_EQ(rows.size(), 3u);
  for (const EvaluationRow& row : rows) {
    EXPECT_EQ(row.stage, "global");
    EXPECT_EQ(row.status.rfind("infeasible: failed:", 0), 0u) << row.status;
    EXPECT_EQ(row.objective, kInfeasiblePenalty);
    EXPECT_EQ(row.seeds, "1");
    const nlohmann::json parameters = nlohmann::json::parse(row.parameters_json);
    ASSERT_TRUE(parameters.contains("triaxial.stability_criterion")) << row.parameters_json;
    EXPECT_GT(parameters["triaxial.stability_criterion"].get<double>(), 0.0);
  }
  fs::remove_all(d);
}

TEST(Calibration, SpecCalibrationTable) {
  const fs::path d = fresh("table");
  fs::create_directories(d);
  std::ifstream base(kSpec);
  std::stringstream text;
  text << base.rdbuf();
  std::ofstream(d / "lab.csv") << "axial_strain,q_pa\n0.01,1000\n0.02,1500\n";
  const std::string table = R"(
[calibration]
parameters = [ { name = "material.friction_deg", lower = 10.0, upper = 45.0 },
               { name = "material.young_pa", lower = 5e6, upper = 2e8, scale = "log" } ]
targets = [ { file = "lab.csv", confining_pa = 50e3 } ]
seeds = 4
budget = 80
)";
  std::ofstream(d / "spec.toml") << text.str() << table;
  const CalibrationTable c = load_calibration_table((d / "spec.toml").string());
  ASSERT_EQ(c.parameters.size(), 2u);
  EXPECT_TRUE(c.parameters[1].log_scale);
  EXPECT_EQ(c.parameters[0].upper, 45.0);
  ASSERT_EQ(c.targets.size(), 1u);  // the file is found beside the spec
  EXPECT_EQ(c.targets[0].q_pa[1], 1500.0);
  EXPECT_EQ(c.seeds, 4);
  EXPECT_EQ(c.budget, 80);
  EXPECT_NO_THROW(load_spec((d / "spec.toml").string()));  // `run` accepts the table and ignores it
  std::ofstream(d / "bad.toml") << text.str() << "[calibration]\nsedes = 3\n";
  EXPECT_THROW(load_calibration_table((d / "bad.toml").string()), SpecError);
  fs::remove_all(d);
}

// The least-squares tuning is an Options struct that explains a bad value before anything runs.
TEST(Calibration, LeastSquaresOptionsExplainBadValues) {
  std::string why;
  EXPECT_TRUE(LeastSquaresOptions{}.IsValid(&why)) << why;
  LeastSquaresOptions o;
  o.global_share = 0;
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_NE(why.find("global_share"), std::string::npos);
  o = {};
  o.initial_trust_region = 0.8;  // above max_trust_region 0.5
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_NE(why.find("initial_trust_region"), std::string::npos);
  EXPECT_STREQ(to_string(LocalStop::budget), "simulation budget reached");
}

// Hertz-Mindlin's parameters are numeric keys like any other: Young's modulus and Poisson's ratio
// calibrate; the linear law's stiffness ratio is refused for a Hertz spec (the law does not read it).
TEST(Calibration, HertzMindlinParametersAreOrdinaryKeys) {
  const std::string hertz = DEMCAL_SOURCE_DIR "/experiments/jimenez/clean_ballast_hertz.toml";
  const LabCurve target = synthetic_target(30, 15e6, {});
  CalibrationProblem p{hertz, {{"sample.particles", "50"}},
                       {parse_parameter("material.young_pa:2e8:5e9:log"), parse_parameter("material.poisson_ratio:0.1:0.4")},
                       {target}, {1}};
  EXPECT_NO_THROW(check_problem(p));
  const std::vector<Override> o = target_overrides(p, {1e9, 0.3}, target);
  const TriaxialSpec spec = load_spec(hertz, o);
  EXPECT_EQ(spec.material.poisson_ratio, 0.3);
  EXPECT_EQ(spec.material.young_pa, 1e9);
  p.parameters[1] = parse_parameter("material.stiffness_ratio:0.1:0.4");
  EXPECT_THROW(check_problem(p), SpecError);
  p.parameters[1] = parse_parameter("material.poisson_ratio:0.1:0.6");  // beyond [0, 0.5)
  EXPECT_THROW(check_problem(p), SpecError);
}
