#pragma once
// The run registry: SQLite in WAL mode. A run is keyed by a hash of (spec after overrides with
// defaults filled in, seed, physics id: engine/physics_id.hpp); asking for a stored key returns the
// stored result instead of simulating, so a build with other physics never sees another's runs
// (they stay in the database, listed as stale). Each run's curve is its own HDF5 file under <db dir>/curves/<key>.h5,
// written and renamed into place before the run's row is inserted in one transaction: a process
// killed at any moment leaves either no row or a complete row whose curve file exists, and SQLite's
// journal keeps the database itself intact. Only one thread may use a Registry (the writer); several
// processes may share one database file on a local disk (each write is one short transaction and
// waits for the others' locks).
#include <cmath>
#include <cstdint>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "run_scalars.hpp"
#include "run_status.hpp"

struct sqlite3;

namespace demcal {


struct StoredRun {
  std::string key;
  std::string spec_toml;
  std::string physics_id;
  uint64_t seed = 0;
  long particles = 0;
  Outcome outcome;  // stored as its text
  long steps = 0;
  double wall_seconds = 0;
  RunScalars scalars;
  std::string summary_json;
  std::string curve_file;  // relative to the database's folder
};

// One evaluation of an optimiser's objective (a calibration): its parameters as a JSON object, the
// replica seeds, the objective and its replica spread, and how many of its runs were simulated.
struct EvaluationRow {
  long evaluation = 0;  // 1-based, in the optimiser's order
  std::string stage, parameters_json, seeds;
  double objective = NAN, replica_sd = NAN;
  std::string status;
  long simulated = 0, cached = 0;
};

// XXH3-128 of a text, as 32 hex digits.
std::string content_hash(const std::string& text);
// XXH3-128 over the three parts, as 32 hex digits.
std::string run_key(const std::string& spec_toml, uint64_t seed, const std::string& physics_id);

class Registry {
 public:
  // Opens or creates the database (and its curves/ folder). Throws std::runtime_error naming the file.
  explicit Registry(const std::string& path);
  ~Registry();
  Registry(const Registry&) = delete;
  Registry& operator=(const Registry&) = delete;

  std::optional<StoredRun> find_run(const std::string& key);
  void store_run(const StoredRun& run);  // one transaction; replaces nothing (INSERT OR IGNORE)
  // Creates the study if new; returns its id.
  long ensure_study(const std::string& kind, const std::string& name, const std::string& command);
  void add_to_study(long study_id, const std::string& run_key, const std::string& label);
  // A rerun of the same study replaces its rows evaluation by evaluation.
  void store_evaluation(long study_id, const EvaluationRow& evaluation);
  std::vector<EvaluationRow> evaluations(long study_id);
  void clear_evaluations(long study_id);
  long count_runs();
  // Stored runs per physics id; and how many were made by physics other than physics_id (stale:
  // kept, never returned as cached to this build).
  std::vector<std::pair<std::string, long>> runs_by_physics_id();
  long stale_runs(const std::string& physics_id);
  std::string integrity_check();  // "ok", or SQLite's first complaint

  const std::string& path() const { return path_; }
  std::string folder() const;                       // where the database lives
  std::string curve_path(const std::string& key) const;  // absolute path of a run's HDF5 file

 private:
  void exec(const std::string& sql);
  void migrate();
  void add_missing_scalar_columns();
  std::string path_;
  ::sqlite3* db_ = nullptr;
};

}  // namespace demcal
