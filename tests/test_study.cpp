// Statistics against known answers, the critical-N rule, replication (thread-count invariance,
// cache hits) and report structure.
#include <algorithm>
#include <gtest/gtest.h>
#include <sqlite3.h>

#include <cstring>
#include <gsl/gsl_randist.h>
#include <gsl/gsl_rng.h>

#include <filesystem>
#include <map>
#include <fstream>
#include <regex>
#include <sstream>

#include "physics_id.hpp"
#include "replication.hpp"
#include "run_h5.hpp"
#include "report.hpp"
#include "spec.hpp"
#include "study.hpp"
#include "helpers.hpp"

using namespace demcal;
using demcal::testing::fresh_dir;
namespace fs = std::filesystem;

TEST(Statistics, StudentQuantilesMatchTables) {
  // Two-sided 95 % values from standard t tables.
  EXPECT_NEAR(student_t_quantile(0.95, 1), 12.706, 1e-3);
  EXPECT_NEAR(student_t_quantile(0.95, 4), 2.776, 1e-3);
  EXPECT_NEAR(student_t_quantile(0.95, 9), 2.262, 1e-3);
  EXPECT_NEAR(student_t_quantile(0.95, 29), 2.045, 1e-3);
  EXPECT_NEAR(student_t_quantile(0.99, 4), 4.604, 1e-3);
}

TEST(Statistics, SampleStatsKnownAnswer) {
  SampleStats s = sample_stats({2, 4, 4, 4, 5, 5, 7, 9});
  EXPECT_EQ(s.n, 8);
  EXPECT_DOUBLE_EQ(s.mean, 5.0);
  EXPECT_NEAR(s.sd, std::sqrt(32.0 / 7.0), 1e-12);  // unbiased
  EXPECT_NEAR(s.halfwidth95, 2.365 * std::sqrt(32.0 / 7.0) / std::sqrt(8.0), 1e-3);
  EXPECT_NEAR(s.cov_ci, s.halfwidth95 / 5.0, 1e-15);
  EXPECT_NEAR(s.cov_classic, s.sd / 5.0, 1e-15);
}

TEST(Statistics, NonFiniteValuesAreLeftOutAndCounted) {
  SampleStats s = sample_stats({1.0, NAN, 3.0});
  EXPECT_EQ(s.n, 2);
  EXPECT_DOUBLE_EQ(s.mean, 2.0);
  SampleStats one = sample_stats({1.0, NAN});
  EXPECT_EQ(one.n, 1);
  EXPECT_TRUE(std::isnan(one.halfwidth95));
}

TEST(Statistics, IntervalCoversTrueMean95Percent) {
  gsl_rng* r = gsl_rng_alloc(gsl_rng_mt19937);
  gsl_rng_set(r, 12345);
  const int trials = 10000;
  int covered = 0;
  for (int t = 0; t < trials; ++t) {
    std::vector<double> v;
    for (int i = 0; i < 5; ++i) v.push_back(10.0 + gsl_ran_gaussian(r, 2.0));
    SampleStats s = sample_stats(v);
    covered += std::abs(s.mean - 10.0) <= s.halfwidth95;
  }
  gsl_rng_free(r);
  EXPECT_NEAR(covered / double(trials), 0.95, 0.01);
}

TEST(CriticalSize, QualifiesFromASize) {
  EXPECT_EQ(critical_size({500, 1000, 2000, 5000}, {{0.2, 0.04, 0.03, 0.01}, {0.1, 0.06, 0.04, 0.02}}, 0.05), 2000);
}

TEST(CriticalSize, NeverQualifies) {
  EXPECT_FALSE(critical_size({500, 1000}, {{0.2, 0.1}}, 0.05).has_value());
  EXPECT_FALSE(critical_size({500, 1000}, {{0.01, 0.2}}, 0.05).has_value());  // the largest fails
}

TEST(CriticalSize, QualifiesThenFailsThenQualifies) {
  // Below at 500, above at 1000: 500 cannot be N_c; from 2000 on it stays below.
  EXPECT_EQ(critical_size({500, 1000, 2000, 5000}, {{0.01, 0.08, 0.03, 0.02}}, 0.05), 2000);
}

TEST(CriticalSize, MissingValueDoesNotQualify) {
  EXPECT_EQ(critical_size({500, 1000, 2000}, {{0.01, NAN, 0.02}}, 0.05), 2000);
  EXPECT_EQ(critical_size({500, 1000}, {{0.01, 0.02}}, 0.05), 500);
}

namespace {
std::vector<ReplicaTask> small_tasks(int seeds) {
  const TriaxialSpec spec = load_spec(DEMCAL_SOURCE_DIR "/experiments/jimenez/clean_ballast.toml",
                                      {{"sample.particles", "150"},
                                       {"triaxial.final_axial_strain", "0.02"},
                                       {"triaxial.strain_rate_per_s", "0.02"}});
  std::vector<ReplicaTask> t;
  for (uint64_t s : replica_seeds(7, seeds)) t.push_back({spec, s, "seed " + std::to_string(s)});
  return t;
}

std::vector<StoredRun> runs_of(const std::vector<ReplicaOutcome>& o) {
  std::vector<StoredRun> r;
  for (const auto& x : o) r.push_back(x.run);
  return r;
}
}  // namespace

TEST(Replication, ResultsDoNotDependOnThreadCount) {
  const fs::path d = fresh_dir("threads");
  const auto tasks = small_tasks(4);
  Registry one((d / "one" / "db.sqlite").string()), two((d / "two" / "db.sqlite").string());
  auto a = run_replicas(tasks, {1}, one, one.ensure_study("replicate", "a", "test"), "test", {});
  auto b = run_replicas(tasks, {2}, two, two.ensure_study("replicate", "b", "test"), "test", {});
  EXPECT_EQ(runs_csv(runs_of(a)), runs_csv(runs_of(b)));
  EXPECT_EQ(stats_csv(study_stats(runs_of(a)), false), stats_csv(study_stats(runs_of(b)), false));
  // Bit-identical, as the README promises: every curve value byte for byte.
  for (size_t k = 0; k < tasks.size(); ++k) {
    ASSERT_EQ(a[k].run.key, b[k].run.key);
    const std::vector<CurveRow> ca = read_run_h5(one.curve_path(a[k].run.key)).curve;
    const std::vector<CurveRow> cb = read_run_h5(two.curve_path(b[k].run.key)).curve;
    ASSERT_EQ(ca.size(), cb.size());
    ASSERT_FALSE(ca.empty());
    EXPECT_EQ(std::memcmp(ca.data(), cb.data(), ca.size() * sizeof(CurveRow)), 0) << tasks[k].label;
  }
  fs::remove_all(d);
}

TEST(Replication, SecondIdenticalStudySimulatesNothing) {
  const fs::path d = fresh_dir("cache");
  const auto tasks = small_tasks(3);
  Registry reg((d / "db.sqlite").string());
  const long study = reg.ensure_study("replicate", "x", "test");
  auto first = run_replicas(tasks, {2}, reg, study, "test", {});
  for (const auto& o : first) EXPECT_FALSE(o.from_cache);
  EXPECT_EQ(reg.count_runs(), 3);
  std::vector<std::string> lines;
  ReplicationLog log{[&](const std::string& m) { lines.push_back(m); }, {}};
  auto second = run_replicas(tasks, {2}, reg, study, "test", log);
  for (const auto& o : second) EXPECT_TRUE(o.from_cache);
  EXPECT_EQ(reg.count_runs(), 3);
  EXPECT_EQ(runs_csv(runs_of(first)), runs_csv(runs_of(second)));
  ASSERT_EQ(lines.size(), 3u);
  EXPECT_NE(lines[0].find("not simulated"), std::string::npos);
  // Another physics id is another run: the stored ones are stale to it, never returned.
  EXPECT_EQ(reg.stale_runs("test"), 0);
  EXPECT_EQ(reg.stale_runs("test-2"), 3);
  auto other = run_replicas({tasks[0]}, {1}, reg, study, "test-2", {});
  EXPECT_FALSE(other[0].from_cache);
  EXPECT_EQ(reg.count_runs(), 4);
  EXPECT_EQ(reg.stale_runs("test-2"), 3);
  // A row whose physics id was changed under its key (an edited database) is not trusted either.
  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open((d / "db.sqlite").c_str(), &db), SQLITE_OK);
  ASSERT_EQ(sqlite3_exec(db, "UPDATE runs SET physics_id = 'edited'", nullptr, nullptr, nullptr), SQLITE_OK);
  sqlite3_close(db);
  EXPECT_FALSE(run_replicas({tasks[1]}, {1}, reg, study, "test", {})[0].from_cache);
  fs::remove_all(d);
}

// A run whose worker throws (an injected exception, as from a bug or an allocation failure) is that
// run's failure: the study finishes with the other runs stored, the failed one named and not
// stored, and a rerun simulates only it.
TEST(Replication, AWorkerExceptionIsThatRunsFailureAndTheStudyFinishes) {
  const fs::path d = fresh_dir("worker_throws");
  Registry reg((d / "db.sqlite").string());
  const auto tasks = small_tasks(4);
  const uint64_t bad_seed = tasks[2].seed;
  auto throwing = [&](const ReplicaTask& t, int threads) {
    if (t.seed == bad_seed) throw std::runtime_error("injected failure");
    return simulate_task(t, threads);
  };
  const long study = reg.ensure_study("replicate", "x", "test");
  std::vector<std::string> lines;
  ReplicationLog log{[&](const std::string& m) { lines.push_back(m); }, {}};
  std::vector<ReplicaOutcome> first;
  ASSERT_NO_THROW(first = run_replicas(tasks, {2}, reg, study, "test", log, throwing));
  ASSERT_EQ(first.size(), 4u);
  for (size_t k = 0; k < first.size(); ++k) {
    EXPECT_EQ(first[k].stored, k != 2) << k;
    EXPECT_EQ(first[k].run.outcome.ok(), k != 2) << first[k].run.outcome.text();
    EXPECT_EQ(first[k].run.seed, tasks[k].seed);
  }
  EXPECT_EQ(first[2].run.outcome.status, RunStatus::failed);
  EXPECT_NE(first[2].run.outcome.reason.find("injected failure"), std::string::npos) << first[2].run.outcome.reason;
  EXPECT_NE(first[2].run.outcome.reason.find(tasks[2].label), std::string::npos) << first[2].run.outcome.reason;
  EXPECT_EQ(first[2].run.key, task_run_key(tasks[2], "test"));
  EXPECT_EQ(reg.count_runs(), 3);
  EXPECT_NE(unstored_runs_note(first).find("1 run ended in an error"), std::string::npos) << unstored_runs_note(first);
  EXPECT_TRUE(std::any_of(lines.begin(), lines.end(), [](const std::string& l) { return l.find("injected failure") != std::string::npos; }));
  // The study's tables list it as failed beside the three that ran.
  const std::string csv = runs_csv(runs_of(first));
  EXPECT_NE(csv.find("injected failure"), std::string::npos) << csv;
  // Rerun on the engine: the three stored runs come from the database, the failed one is simulated.
  const auto second = run_replicas(tasks, {2}, reg, study, "test", {});
  for (size_t k = 0; k < second.size(); ++k) {
    EXPECT_EQ(second[k].from_cache, k != 2) << k;
    EXPECT_TRUE(second[k].stored && second[k].run.outcome.ok()) << second[k].run.outcome.text();
  }
  EXPECT_EQ(reg.count_runs(), 4);
  EXPECT_TRUE(unstored_runs_note(second).empty());
  EXPECT_EQ(reg.integrity_check(), "ok");
  fs::remove_all(d);
}

// A run that cannot be stored (here the curves folder is a file: as for a full disk, the HDF5
// write fails) stops the study cleanly: an exception that says what was kept, no std::terminate,
// no row without its curve, the database intact.
TEST(Replication, AStoreThatFailsStopsTheStudyCleanly) {
  const fs::path d = fresh_dir("store_fails");
  Registry reg((d / "db.sqlite").string());
  fs::remove_all(d / "curves");
  std::ofstream(d / "curves") << "not a folder";
  const auto tasks = small_tasks(3);
  try {
    run_replicas(tasks, {2}, reg, reg.ensure_study("replicate", "x", "test"), "test", {});
    ADD_FAILURE() << "the failed store was not reported";
  } catch (const SpecError&) {
    ADD_FAILURE() << "a storage failure is not bad input";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("could not store run"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("rerun the same command"), std::string::npos) << e.what();
  }
  EXPECT_EQ(reg.count_runs(), 0);
  EXPECT_EQ(reg.integrity_check(), "ok");
  fs::remove_all(d);
}

// A database of the first schema (FNV-1a keys over the engine version "0.1.0") opens, keeps its
// rows, and lists them as stale: no key of this build can match one of them.
TEST(Registry, FirstSchemaDatabaseIsMigratedAndItsRunsAreStale) {
  const fs::path d = fresh_dir("migrate");
  const std::string path = (d / "db.sqlite").string();
  {
    sqlite3* db = nullptr;
    ASSERT_EQ(sqlite3_open(path.c_str(), &db), SQLITE_OK);
    const char* old_schema =
        "CREATE TABLE experiments (id INTEGER PRIMARY KEY, spec_hash TEXT UNIQUE NOT NULL, spec_toml TEXT NOT NULL, created_at TEXT NOT NULL);"
        "CREATE TABLE runs (run_key TEXT PRIMARY KEY, experiment_id INTEGER NOT NULL REFERENCES experiments(id),"
        " seed INTEGER NOT NULL, particles INTEGER NOT NULL, engine_version TEXT NOT NULL, status TEXT NOT NULL,"
        " finished_at TEXT NOT NULL, wall_seconds REAL, steps INTEGER, e0 REAL, q_peak_pa REAL, axial_strain_at_peak REAL,"
        " phi_peak_deg REAL, E0_pa REAL, q_ult_pa REAL, E50_pa REAL, fit_rmse_pa REAL, fit_status TEXT,"
        " summary_json TEXT NOT NULL, curve_file TEXT NOT NULL);"
        "INSERT INTO experiments VALUES (1, 'a1b2c3d4e5f60718', '[sample]', '2026-01-01');"
        "INSERT INTO runs (run_key, experiment_id, seed, particles, engine_version, status, finished_at, summary_json,"
        " curve_file) VALUES ('0123456789abcdef', 1, 1, 100, '0.1.0', 'ok', '2026-01-01', '{}', 'curves/x.h5');";
    ASSERT_EQ(sqlite3_exec(db, old_schema, nullptr, nullptr, nullptr), SQLITE_OK);
    sqlite3_close(db);
  }
  Registry reg(path);
  EXPECT_EQ(reg.count_runs(), 1);
  EXPECT_EQ(reg.stale_runs(kPhysicsId), 1);
  const auto by_id = reg.runs_by_physics_id();
  ASSERT_EQ(by_id.size(), 1u);
  EXPECT_EQ(by_id[0].first, "0.1.0");
  ASSERT_TRUE(reg.find_run("0123456789abcdef"));
  EXPECT_EQ(reg.find_run("0123456789abcdef")->physics_id, "0.1.0");
  EXPECT_EQ(run_key("[sample]", 1, kPhysicsId).size(), 32u);
  fs::remove_all(d);
}

TEST(Report, EveryPlotTheMarkdownNamesExists) {
  const fs::path d = fresh_dir("report");
  Registry reg((d / "db.sqlite").string());
  const TriaxialSpec base = small_tasks(1)[0].spec;
  std::vector<ReplicaTask> tasks;
  for (long n : {100L, 150L}) {
    const TriaxialSpec s = load_spec(DEMCAL_SOURCE_DIR "/experiments/jimenez/clean_ballast.toml",
                                     {{"sample.particles", std::to_string(n)},
                                      {"triaxial.final_axial_strain", "0.02"},
                                      {"triaxial.strain_rate_per_s", "0.02"}});
    for (uint64_t seed : replica_seeds(1, 3)) tasks.push_back({s, seed, "N"});
  }
  auto runs = runs_of(run_replicas(tasks, {2}, reg, reg.ensure_study("cov-study", "r", "t"), "test", {}));
  for (const std::string kind : {"cov-study", "replicate"}) {
    const fs::path out = d / kind;
    fs::create_directories(out);
    StudyInfo info{kind, "demcal " + kind + " ...", "spec.toml", "test", reg.path(), 0.05, {"E0_pa", "q_ult_pa"}};
    auto plots = write_study_report(out.string(), info, runs, reg);
    EXPECT_GE(plots.size(), 2u);
    std::ifstream md(out / "report.md");
    std::stringstream text;
    text << md.rdbuf();
    const std::string s = text.str();
    std::regex image(R"(!\[[^\]]*\]\(([^)]+)\))");
    int named = 0;
    for (auto it = std::sregex_iterator(s.begin(), s.end(), image); it != std::sregex_iterator(); ++it, ++named) {
      const fs::path p = out / (*it)[1].str();
      EXPECT_TRUE(fs::exists(p)) << p;
      EXPECT_GT(fs::exists(p) ? fs::file_size(p) : 0, 1000u) << p;
    }
    EXPECT_EQ(named, static_cast<int>(plots.size()));
    EXPECT_NE(s.find("demcal " + kind), std::string::npos);  // the reproducing command
    if (std::string(kind) == "cov-study") {
      EXPECT_NE(s.find("How many particles"), std::string::npos);
    }
  }
  fs::remove_all(d);
}

// The runs table is generated from the run-scalar list (run_scalars.hpp): one REAL column per
// scalar, each stored and found with its own value; a database that lacks a listed column (made
// before the scalar was added) gains it on opening and keeps its rows.
TEST(RunScalarList, DrivesTheRegistrySchema) {
  const fs::path d = fresh_dir("scalar_schema");
  const std::string path = (d / "db.sqlite").string();
  auto columns = [&] {
    sqlite3* db = nullptr;
    sqlite3_open(path.c_str(), &db);
    sqlite3_stmt* q = nullptr;
    sqlite3_prepare_v2(db, "SELECT name, type FROM pragma_table_info('runs')", -1, &q, nullptr);
    std::map<std::string, std::string> out;
    while (sqlite3_step(q) == SQLITE_ROW)
      out[reinterpret_cast<const char*>(sqlite3_column_text(q, 0))] = reinterpret_cast<const char*>(sqlite3_column_text(q, 1));
    sqlite3_finalize(q);
    sqlite3_close(db);
    return out;
  };
  StoredRun run;
  run.key = "k1", run.spec_toml = "[sample]", run.physics_id = kPhysicsId, run.curve_file = "curves/k1.h5";
  double v = 0.5;
  for (const RunScalarField& f : kRunScalarFields) run.scalars.*f.member = (v *= 3.0);
  run.scalars.fit_status = "ok";
  {
    Registry reg(path);
    reg.store_run(run);
  }
  const auto cols = columns();
  for (const RunScalarField& f : kRunScalarFields) EXPECT_EQ(cols.count(f.name) ? cols.at(f.name) : "", "REAL") << f.name;
  {
    Registry reg(path);
    const auto back = reg.find_run("k1");
    ASSERT_TRUE(back);
    for (const RunScalarField& f : kRunScalarFields) EXPECT_EQ(back->scalars.*f.member, run.scalars.*f.member) << f.name;
  }
  // An older database without the last listed column.
  const std::string last = std::end(kRunScalarFields)[-1].name;
  {
    sqlite3* db = nullptr;
    sqlite3_open(path.c_str(), &db);
    ASSERT_EQ(sqlite3_exec(db, ("ALTER TABLE runs DROP COLUMN " + last).c_str(), nullptr, nullptr, nullptr), SQLITE_OK);
    sqlite3_close(db);
  }
  EXPECT_EQ(columns().count(last), 0u);
  {
    Registry reg(path);
    EXPECT_EQ(reg.count_runs(), 1);
    const auto back = reg.find_run("k1");
    ASSERT_TRUE(back);
    EXPECT_TRUE(std::isnan(back->scalars.*std::end(kRunScalarFields)[-1].member));
    EXPECT_EQ(back->scalars.e0, run.scalars.e0);
  }
  EXPECT_EQ(columns().count(last), 1u);
  fs::remove_all(d);
}
