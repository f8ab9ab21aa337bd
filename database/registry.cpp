#include "registry.hpp"

#include <sqlite3.h>
#include <unistd.h>
#include <xxhash.h>

#include <cmath>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <iterator>
#include <stdexcept>

namespace fs = std::filesystem;

namespace demcal {

namespace {

const char* kSchema = R"(
CREATE TABLE IF NOT EXISTS experiments (
  id INTEGER PRIMARY KEY, spec_hash TEXT UNIQUE NOT NULL, spec_toml TEXT NOT NULL, created_at TEXT NOT NULL);
CREATE TABLE IF NOT EXISTS runs (
  run_key TEXT PRIMARY KEY, experiment_id INTEGER NOT NULL REFERENCES experiments(id),
  seed INTEGER NOT NULL, particles INTEGER NOT NULL, physics_id TEXT NOT NULL, status TEXT NOT NULL,
  finished_at TEXT NOT NULL, wall_seconds REAL, steps INTEGER,
  @SCALARS@ fit_status TEXT, summary_json TEXT NOT NULL, curve_file TEXT NOT NULL);
CREATE TABLE IF NOT EXISTS studies (
  id INTEGER PRIMARY KEY, kind TEXT NOT NULL, name TEXT NOT NULL, command TEXT NOT NULL, created_at TEXT NOT NULL,
  UNIQUE (kind, name));
CREATE TABLE IF NOT EXISTS study_runs (
  study_id INTEGER NOT NULL REFERENCES studies(id), run_key TEXT NOT NULL REFERENCES runs(run_key), label TEXT,
  PRIMARY KEY (study_id, run_key));
CREATE TABLE IF NOT EXISTS evaluations (
  study_id INTEGER NOT NULL REFERENCES studies(id), evaluation INTEGER NOT NULL, stage TEXT NOT NULL,
  parameters_json TEXT NOT NULL, seeds TEXT NOT NULL, objective REAL, replica_sd REAL, status TEXT NOT NULL,
  simulated INTEGER NOT NULL, cached INTEGER NOT NULL, recorded_at TEXT NOT NULL,
  PRIMARY KEY (study_id, evaluation));
)";

// "e0 REAL, q_peak_pa REAL, ..." for the schema, or "e0, q_peak_pa, ..." (prefixed) for a statement.
std::string scalar_columns(const char* prefix, const char* suffix) {
  std::string out;
  for (const RunScalarField& f : kRunScalarFields) out += std::string(prefix) + f.name + suffix + ", ";
  return out;
}

std::string schema_sql() {
  std::string s = kSchema;
  s.replace(s.find("@SCALARS@"), 9, scalar_columns("", " REAL"));
  return s;
}

constexpr int kScalarCount = static_cast<int>(std::size(kRunScalarFields));

std::string now_utc() {
  std::time_t t = std::time(nullptr);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", std::gmtime(&t));
  return buf;
}

std::string hex128(XXH128_hash_t h) {
  char buf[33];
  std::snprintf(buf, sizeof buf, "%016llx%016llx", static_cast<unsigned long long>(h.high64),
                static_cast<unsigned long long>(h.low64));
  return buf;
}

// The schema this build writes (PRAGMA user_version). 0: the first databases (16-digit FNV-1a keys
// over the engine version "0.1.0"); 1: XXH3-128 keys over the physics id.
constexpr int kSchemaVersion = 1;

// A prepared statement that finalizes itself.
struct Statement {
  sqlite3_stmt* s = nullptr;
  Statement(sqlite3* db, const char* sql, const std::string& path) {
    if (sqlite3_prepare_v2(db, sql, -1, &s, nullptr) != SQLITE_OK)
      throw std::runtime_error(path + ": SQLite: " + sqlite3_errmsg(db));
  }
  ~Statement() { sqlite3_finalize(s); }
  void text(int i, const std::string& v) { sqlite3_bind_text(s, i, v.c_str(), -1, SQLITE_TRANSIENT); }
  void integer(int i, long long v) { sqlite3_bind_int64(s, i, v); }
  void real(int i, double v) {
    if (std::isfinite(v)) sqlite3_bind_double(s, i, v);
    else sqlite3_bind_null(s, i);
  }
  double col_real(int i) { return sqlite3_column_type(s, i) == SQLITE_NULL ? NAN : sqlite3_column_double(s, i); }
  std::string col_text(int i) {
    const unsigned char* t = sqlite3_column_text(s, i);
    return t ? reinterpret_cast<const char*>(t) : "";
  }
};

}  // namespace

std::string content_hash(const std::string& text) { return hex128(XXH3_128bits(text.data(), text.size())); }

std::string run_key(const std::string& spec_toml, uint64_t seed, const std::string& physics_id) {
  return content_hash(spec_toml + "\nseed=" + std::to_string(seed) + "\nphysics=" + physics_id);
}

Registry::Registry(const std::string& path) : path_(path) {
  std::error_code ec;
  const fs::path folder = fs::absolute(path).parent_path();
  fs::create_directories(folder / "curves", ec);
  if (ec) throw std::runtime_error(path + ": cannot create " + (folder / "curves").string() + ": " + ec.message());
  if (sqlite3_open_v2(path.c_str(), &db_, SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE, nullptr) != SQLITE_OK) {
    std::string msg = db_ ? sqlite3_errmsg(db_) : "out of memory";
    sqlite3_close(db_);
    db_ = nullptr;
    throw std::runtime_error(path + ": cannot open the run database: " + msg);
  }
  // Other processes may hold the write lock for a commit (several studies on one database): wait.
  sqlite3_busy_timeout(db_, 120000);
  try {
    exec("PRAGMA journal_mode=WAL;");
    exec("PRAGMA synchronous=NORMAL;");  // WAL + NORMAL survives a killed process; only power loss can drop the last commits
    exec("PRAGMA foreign_keys=ON;");
    exec("BEGIN IMMEDIATE;");
    try {
      migrate();
      exec(schema_sql());
      add_missing_scalar_columns();
      exec("PRAGMA user_version = " + std::to_string(kSchemaVersion) + ";");
    } catch (...) {
      sqlite3_exec(db_, "ROLLBACK;", nullptr, nullptr, nullptr);
      throw;
    }
    exec("COMMIT;");
  } catch (...) {
    sqlite3_close(db_);
    db_ = nullptr;
    throw;
  }
}

// Brings an older database to this schema inside the opening transaction, keeping every row. The
// first databases keyed runs by FNV-1a over the engine version "0.1.0": their rows keep those keys
// and that version as their physics id, so no build of this schema can take them for its own runs
// (they are listed as stale; see stale_runs).
void Registry::migrate() {
  Statement v(db_, "PRAGMA user_version", path_);
  sqlite3_step(v.s);
  const int version = sqlite3_column_int(v.s, 0);
  if (version > kSchemaVersion)
    throw std::runtime_error(path_ + ": the run database has schema " + std::to_string(version) + ", newer than this demcal's " +
                             std::to_string(kSchemaVersion) + "; use the demcal that made it, or another --db");
  if (version >= 1) return;
  Statement c(db_, "SELECT COUNT(*) FROM pragma_table_info('runs') WHERE name = 'engine_version'", path_);
  sqlite3_step(c.s);
  if (sqlite3_column_int(c.s, 0) == 1) exec("ALTER TABLE runs RENAME COLUMN engine_version TO physics_id;");
}

// A database made before a run scalar was added to the list gains its column (NULL for old runs).
void Registry::add_missing_scalar_columns() {
  for (const RunScalarField& f : kRunScalarFields) {
    Statement c(db_, "SELECT COUNT(*) FROM pragma_table_info('runs') WHERE name = ?", path_);
    c.text(1, f.name);
    sqlite3_step(c.s);
    if (sqlite3_column_int(c.s, 0) == 0) exec(std::string("ALTER TABLE runs ADD COLUMN ") + f.name + " REAL;");
  }
}

Registry::~Registry() { sqlite3_close(db_); }

void Registry::exec(const std::string& sql) {
  char* err = nullptr;
  if (sqlite3_exec(db_, sql.c_str(), nullptr, nullptr, &err) != SQLITE_OK) {
    std::string msg = err ? err : "unknown error";
    sqlite3_free(err);
    throw std::runtime_error(path_ + ": SQLite: " + msg);
  }
}

std::string Registry::folder() const { return fs::absolute(path_).parent_path().string(); }
std::string Registry::curve_path(const std::string& key) const { return (fs::path(folder()) / "curves" / (key + ".h5")).string(); }

std::optional<StoredRun> Registry::find_run(const std::string& key) {
  const std::string sql = "SELECT r.seed, r.particles, r.physics_id, r.status, r.wall_seconds, r.steps, " +
                          scalar_columns("r.", "") +
                          "r.fit_status, r.summary_json, r.curve_file, e.spec_toml FROM runs r JOIN experiments e ON "
                          "e.id = r.experiment_id WHERE r.run_key = ?";
  Statement q(db_, sql.c_str(), path_);
  q.text(1, key);
  if (sqlite3_step(q.s) != SQLITE_ROW) return std::nullopt;
  StoredRun r;
  r.key = key;
  r.seed = static_cast<uint64_t>(sqlite3_column_int64(q.s, 0));
  r.particles = sqlite3_column_int64(q.s, 1);
  r.physics_id = q.col_text(2);
  r.outcome = Outcome::parse(q.col_text(3));
  r.wall_seconds = q.col_real(4);
  r.steps = sqlite3_column_int64(q.s, 5);
  int c = 6;
  for (const RunScalarField& f : kRunScalarFields) r.scalars.*f.member = q.col_real(c++);
  r.scalars.fit_status = q.col_text(c++);
  r.summary_json = q.col_text(c++);
  r.curve_file = q.col_text(c++);
  r.spec_toml = q.col_text(c++);
  return r;
}

void Registry::store_run(const StoredRun& r) {
  exec("BEGIN IMMEDIATE;");
  try {
    const std::string spec_hash = content_hash(r.spec_toml);
    {
      Statement e(db_, "INSERT OR IGNORE INTO experiments (spec_hash, spec_toml, created_at) VALUES (?, ?, ?)", path_);
      e.text(1, spec_hash), e.text(2, r.spec_toml), e.text(3, now_utc());
      if (sqlite3_step(e.s) != SQLITE_DONE) throw std::runtime_error(path_ + ": SQLite: " + sqlite3_errmsg(db_));
    }
    std::string placeholders;
    for (int k = 0; k < kScalarCount; ++k) placeholders += "?, ";
    const std::string sql = "INSERT OR IGNORE INTO runs (run_key, experiment_id, seed, particles, physics_id, status, "
                            "finished_at, wall_seconds, steps, " + scalar_columns("", "") +
                            "fit_status, summary_json, curve_file) VALUES (?, (SELECT id FROM experiments WHERE "
                            "spec_hash = ?), ?, ?, ?, ?, ?, ?, ?, " + placeholders + "?, ?, ?)";
    Statement q(db_, sql.c_str(), path_);
    q.text(1, r.key), q.text(2, spec_hash), q.integer(3, static_cast<long long>(r.seed)), q.integer(4, r.particles);
    q.text(5, r.physics_id), q.text(6, r.outcome.text()), q.text(7, now_utc()), q.real(8, r.wall_seconds);
    q.integer(9, r.steps);
    int c = 10;
    for (const RunScalarField& f : kRunScalarFields) q.real(c++, r.scalars.*f.member);
    q.text(c++, r.scalars.fit_status), q.text(c++, r.summary_json), q.text(c++, r.curve_file);
    if (sqlite3_step(q.s) != SQLITE_DONE) throw std::runtime_error(path_ + ": SQLite: " + sqlite3_errmsg(db_));
  } catch (...) {
    sqlite3_exec(db_, "ROLLBACK;", nullptr, nullptr, nullptr);
    throw;
  }
  exec("COMMIT;");
}

long Registry::ensure_study(const std::string& kind, const std::string& name, const std::string& command) {
  {
    Statement q(db_, "INSERT OR IGNORE INTO studies (kind, name, command, created_at) VALUES (?, ?, ?, ?)", path_);
    q.text(1, kind), q.text(2, name), q.text(3, command), q.text(4, now_utc());
    if (sqlite3_step(q.s) != SQLITE_DONE) throw std::runtime_error(path_ + ": SQLite: " + sqlite3_errmsg(db_));
  }
  Statement q(db_, "SELECT id FROM studies WHERE kind = ? AND name = ?", path_);
  q.text(1, kind), q.text(2, name);
  if (sqlite3_step(q.s) != SQLITE_ROW) throw std::runtime_error(path_ + ": study row missing after insert");
  return sqlite3_column_int64(q.s, 0);
}

void Registry::add_to_study(long study_id, const std::string& key, const std::string& label) {
  Statement q(db_, "INSERT OR IGNORE INTO study_runs (study_id, run_key, label) VALUES (?, ?, ?)", path_);
  q.integer(1, study_id), q.text(2, key), q.text(3, label);
  if (sqlite3_step(q.s) != SQLITE_DONE) throw std::runtime_error(path_ + ": SQLite: " + sqlite3_errmsg(db_));
}

void Registry::store_evaluation(long study_id, const EvaluationRow& e) {
  Statement q(db_,
              "INSERT OR REPLACE INTO evaluations (study_id, evaluation, stage, parameters_json, seeds, objective, "
              "replica_sd, status, simulated, cached, recorded_at) VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)",
              path_);
  q.integer(1, study_id), q.integer(2, e.evaluation), q.text(3, e.stage), q.text(4, e.parameters_json);
  q.text(5, e.seeds), q.real(6, e.objective), q.real(7, e.replica_sd), q.text(8, e.status);
  q.integer(9, e.simulated), q.integer(10, e.cached), q.text(11, now_utc());
  if (sqlite3_step(q.s) != SQLITE_DONE) throw std::runtime_error(path_ + ": SQLite: " + sqlite3_errmsg(db_));
}

void Registry::clear_evaluations(long study_id) {
  Statement q(db_, "DELETE FROM evaluations WHERE study_id = ?", path_);
  q.integer(1, study_id);
  if (sqlite3_step(q.s) != SQLITE_DONE) throw std::runtime_error(path_ + ": SQLite: " + sqlite3_errmsg(db_));
}

std::vector<EvaluationRow> Registry::evaluations(long study_id) {
  Statement q(db_,
              "SELECT evaluation, stage, parameters_json, seeds, objective, replica_sd, status, simulated, cached "
              "FROM evaluations WHERE study_id = ? ORDER BY evaluation",
              path_);
  q.integer(1, study_id);
  std::vector<EvaluationRow> rows;
  while (sqlite3_step(q.s) == SQLITE_ROW) {
    EvaluationRow e;
    e.evaluation = sqlite3_column_int64(q.s, 0);
    e.stage = q.col_text(1), e.parameters_json = q.col_text(2), e.seeds = q.col_text(3);
    e.objective = q.col_real(4), e.replica_sd = q.col_real(5), e.status = q.col_text(6);
    e.simulated = sqlite3_column_int64(q.s, 7), e.cached = sqlite3_column_int64(q.s, 8);
    rows.push_back(e);
  }
  return rows;
}

std::vector<std::pair<std::string, long>> Registry::runs_by_physics_id() {
  Statement q(db_, "SELECT physics_id, COUNT(*) FROM runs GROUP BY physics_id ORDER BY physics_id", path_);
  std::vector<std::pair<std::string, long>> out;
  while (sqlite3_step(q.s) == SQLITE_ROW) out.emplace_back(q.col_text(0), sqlite3_column_int64(q.s, 1));
  return out;
}

long Registry::stale_runs(const std::string& physics_id) {
  Statement q(db_, "SELECT COUNT(*) FROM runs WHERE physics_id != ?", path_);
  q.text(1, physics_id);
  sqlite3_step(q.s);
  return sqlite3_column_int64(q.s, 0);
}

std::string Registry::integrity_check() {
  Statement q(db_, "PRAGMA integrity_check", path_);
  return sqlite3_step(q.s) == SQLITE_ROW ? q.col_text(0) : std::string("no answer");
}

long Registry::count_runs() {
  Statement q(db_, "SELECT COUNT(*) FROM runs", path_);
  sqlite3_step(q.s);
  return sqlite3_column_int64(q.s, 0);
}

}  // namespace demcal
