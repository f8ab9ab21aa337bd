// Curve metrics against known answers, and the run files.
#include <gtest/gtest.h>

#include <algorithm>

#include <filesystem>
#include <random>

#include "curve_metrics.hpp"
#include "run_h5.hpp"
#include "run_outputs.hpp"
#include "study.hpp"
#include "vec3.hpp"

#include <fmt/format.h>
#include <nlohmann/json.hpp>

using namespace demcal;

TEST(Metrics, HyperbolicFitRecoversExactParameters) {
  std::vector<double> eps, q;
  for (int i = 0; i <= 80; ++i) {
    const double e = 0.0025 * i;
    eps.push_back(e);
    q.push_back(e / (1.0 / 2.3e6 + e / 5.9e4));
  }
  HyperbolicFit f = fit_hyperbolic(eps, q);
  ASSERT_TRUE(f.ok) << f.message;
  EXPECT_NEAR(f.E0_pa, 2.3e6, 2.3e6 * 1e-6);
  EXPECT_NEAR(f.q_ult_pa, 5.9e4, 5.9e4 * 1e-6);
  EXPECT_LT(f.rmse_pa, 1e-3);
}

TEST(Metrics, HyperbolicFitOnNoisyCurveReportsResidual) {
  std::mt19937_64 gen(1);
  std::normal_distribution<double> noise(0.0, 1000.0);
  std::vector<double> eps, q;
  for (int i = 0; i <= 80; ++i) {
    const double e = 0.0025 * i;
    eps.push_back(e);
    q.push_back(e / (1.0 / 2e6 + e / 6e4) + noise(gen));
  }
  HyperbolicFit f = fit_hyperbolic(eps, q);
  ASSERT_TRUE(f.ok);
  EXPECT_NEAR(f.q_ult_pa, 6e4, 3e3);
  EXPECT_NEAR(f.rmse_pa, 1000.0, 250.0);
}

TEST(Metrics, FitOfAFlatCurveFailsCleanly) {
  HyperbolicFit f = fit_hyperbolic({0.0, 0.01, 0.02}, {0.0, 0.0, 0.0});
  EXPECT_FALSE(f.ok);
  EXPECT_FALSE(f.message.empty());
}

TEST(Metrics, PeakAndE50) {
  std::vector<CurveRow> curve;
  // q rises linearly at 1 MPa per unit strain to 10 kPa at 1 %, then falls.
  for (int i = 0; i <= 20; ++i) {
    CurveRow r{};
    r.axial_strain = 0.001 * i;
    r.q_pa = i <= 10 ? 1e6 * r.axial_strain : 1e4 - 1e5 * (r.axial_strain - 0.01);
    r.sigma3_pa = 5e4;
    r.sigma1_pa = r.sigma3_pa + r.q_pa;
    r.phi_mob_deg = std::asin(r.q_pa / (r.sigma1_pa + r.sigma3_pa)) * 180 / kPi;
    curve.push_back(r);
  }
  CurveMetrics m = curve_metrics(curve);
  EXPECT_DOUBLE_EQ(m.q_peak_pa, 1e4);
  EXPECT_DOUBLE_EQ(m.axial_strain_at_peak, 0.01);
  EXPECT_NEAR(m.E50_pa, 1e6, 1e-6);
  EXPECT_NEAR(m.phi_peak_deg, std::asin(1e4 / 1.1e5) * 180 / kPi, 1e-12);
}

TEST(RunFile, Hdf5RoundTrip) {
  RunFile f;
  f.spec_toml = "[sample]\nparticles = 10\n";
  f.seed = 1234567890123ULL;
  f.outcome = {};
  f.summary_json = "{\"a\": 1}";
  f.physics_id = "test";
  for (int i = 0; i < 5; ++i) {
    CurveRow r{};
    for (int c = 0; c < kCurveColumnCount; ++c) curve_value(r, c) = i * 10 + c + 0.5;
    f.curve.push_back(r);
  }
  const auto path = (std::filesystem::temp_directory_path() / "demcal_test_run.h5").string();
  write_run_h5(path, f);
  RunFile g = read_run_h5(path);
  EXPECT_EQ(g.spec_toml, f.spec_toml);
  EXPECT_EQ(g.seed, f.seed);
  EXPECT_EQ(g.outcome, f.outcome);
  EXPECT_EQ(g.summary_json, f.summary_json);
  ASSERT_EQ(g.curve.size(), 5u);
  for (int c = 0; c < kCurveColumnCount; ++c) EXPECT_EQ(curve_value(g.curve[4], c), curve_value(f.curve[4], c));
  EXPECT_TRUE(g.fabric.empty());  // no /fabric unless the run took snapshots
  // With fabric snapshots: /fabric, one dataset per column, read back by name.
  f.fabric = {{"axial_strain", {0.0, 0.01, 0.02}}, {"a", {0.01, 0.2, 0.31}}};
  write_run_h5(path, f);
  g = read_run_h5(path);
  ASSERT_EQ(g.fabric.size(), 2u);
  for (const auto& [name, values] : f.fabric) {
    const auto it = std::find_if(g.fabric.begin(), g.fabric.end(), [&](const auto& c) { return c.first == name; });
    ASSERT_NE(it, g.fabric.end()) << name;
    EXPECT_EQ(it->second, values) << name;
  }
  std::filesystem::remove(path);
}

// JSON goes through one library: messages with quotes, backslashes and newlines (a spec's path, a
// TOML string in a reason) come back as written, and missing numbers are null.
TEST(Json, SummaryKeepsAwkwardTextAndWritesMissingNumbersAsNull) {
  TriaxialResult r;
  r.outcome = Outcome::failed("use sample.clump_placement = \"insert\"\n\tin C:\\specs\\a.toml");
  r.warnings = {"inertial number \"high\"", "second"};
  r.particles = 10;
  const nlohmann::json j = nlohmann::json::parse(summary_json(r, CurveMetrics{}, 7));
  EXPECT_EQ(j["status"], r.outcome.text());
  EXPECT_EQ(Outcome::parse(j["status"].get<std::string>()), r.outcome);
  EXPECT_EQ(j["warnings"][0], r.warnings[0]);
  EXPECT_EQ(j["seed"], 7);
  EXPECT_TRUE(j["e0"].is_null());
  EXPECT_TRUE(j["q_peak_pa"].is_null());
  CriticalSize c;
  c.threshold = 0.05;
  c.quantities = {"E0_pa"};
  c.per_quantity = {std::nullopt};
  c.overall = 2000;
  const nlohmann::json k = nlohmann::json::parse(critical_json(c));
  EXPECT_TRUE(k["critical_N"]["E0_pa"].is_null());
  EXPECT_EQ(k["overall"], 2000);
}

// The run-scalar list (run_scalars.hpp) drives every writer and reader: each listed field appears,
// in list order, in summary.json, runs.csv, run.h5's /scalars and the registry's runs table, and
// each comes back with its own value. A writer that names fields by hand fails here when a row is
// added to the list.
namespace {
RunScalars distinct_scalars() {
  RunScalars s;
  double v = 1.25;
  for (const RunScalarField& f : kRunScalarFields) s.*f.member = (v *= 1.5);
  s.fit_status = "failed: \"odd\", text";
  return s;
}
}  // namespace

TEST(RunScalarList, DrivesSummaryJsonAndRunsCsv) {
  TriaxialResult r;
  r.particles = 10, r.e0 = 0.7;
  CurveMetrics m;
  m.q_peak_pa = 5e4, m.axial_strain_at_peak = 0.05, m.phi_peak_deg = 30, m.E50_pa = 1e6;
  m.fit.ok = true, m.fit.E0_pa = 2e6, m.fit.q_ult_pa = 6e4, m.fit.rmse_pa = 100;
  // A clean run has no VCI or fines: they are empty (null), as in older databases' rows.
  const nlohmann::json clean = nlohmann::json::parse(summary_json(r, m, 3));
  EXPECT_TRUE(clean["vci"].is_null() && clean["fines"].is_null());
  r.fines = 120, r.vci = 0.2;  // a fouled run reports every scalar
  const RunScalars s = run_scalars(r, m);
  const nlohmann::json j = nlohmann::json::parse(summary_json(r, m, 3));
  for (const RunScalarField& f : kRunScalarFields) {
    ASSERT_TRUE(j.contains(f.name)) << f.name;
    EXPECT_EQ(j[f.name].get<double>(), s.*f.member) << f.name;
    EXPECT_TRUE(std::isfinite(s.*f.member)) << f.name << " is computed by run_scalars()";
  }
  EXPECT_EQ(j["fit_status"], "ok");

  StoredRun run;
  run.key = "k", run.scalars = distinct_scalars();
  const std::string csv = runs_csv({run});
  const std::string header = csv.substr(0, csv.find('\n'));
  std::string expected = "N,seed,run_key,status,";
  for (const RunScalarField& f : kRunScalarFields) expected += std::string(f.name) + ",";
  EXPECT_EQ(header, expected + "fit_status");
  std::string row = csv.substr(csv.find('\n') + 1);
  for (const RunScalarField& f : kRunScalarFields) EXPECT_NE(row.find(fmt::format("{:.10g}", run.scalars.*f.member)), std::string::npos) << f.name;
  // Every study quantity is a listed scalar marked study.
  for (const std::string& q : kStudyQuantities) EXPECT_TRUE(find_run_scalar(q) && find_run_scalar(q)->study) << q;
}

TEST(RunScalarList, DrivesRunH5) {
  const std::string path = (std::filesystem::temp_directory_path() / "demcal_scalars_test.h5").string();
  RunFile f;
  f.spec_toml = "x", f.scalars = distinct_scalars();
  write_run_h5(path, f);
  const RunFile g = read_run_h5(path);
  for (const RunScalarField& field : kRunScalarFields) EXPECT_EQ(g.scalars.*field.member, f.scalars.*field.member) << field.name;
  EXPECT_EQ(g.scalars.fit_status, f.scalars.fit_status);
  std::filesystem::remove(path);
}

// Statuses are an enum with a reason; their stored text reads back to the same outcome.
TEST(Outcome, TextRoundTripsThroughParse) {
  for (const Outcome& o : {Outcome{}, Outcome::failed("isotropic compression did not converge: ok?"),
                           Outcome::bad_input("spec.toml: key 'x': failed: nested")}) {
    EXPECT_EQ(Outcome::parse(o.text()), o) << o.text();
  }
  EXPECT_EQ(Outcome::failed("x").text(), "failed: x");
  EXPECT_EQ(Outcome::bad_input("y").text(), "bad input: y");
  // Text no writer of this build makes is kept whole, as a failure.
  EXPECT_EQ(Outcome::parse("crashed"), Outcome::failed("crashed"));
}
