#pragma once
// The replication manager: runs many (spec, seed) tasks on a thread pool, or under mpirun on the
// MPI worker ranks (mpi_dispatch.hpp), longest first. Workers only simulate; the calling thread is
// the single writer that stores each finished run (HDF5 curve file, then its registry row). Tasks
// already in the registry are returned without simulating. Results are placed by task index, so
// they are identical for any thread count, rank count and order of completion: a run's randomness
// comes from its own seed only, and its bits do not depend on its engine threads.
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "curve_metrics.hpp"
#include "registry.hpp"
#include "run_message.hpp"
#include "shear_box.hpp"
#include "spec.hpp"
#include "triaxial.hpp"
#include "workers.hpp"

namespace demcal {

struct ReplicaTask {
  ReplicaTask() = default;
  ReplicaTask(TriaxialSpec spec_, uint64_t seed_, std::string label_, std::optional<ShearBoxOptions> shear_box_ = std::nullopt,
              std::string command_ = "")
      : spec(std::move(spec_)), seed(seed_), label(std::move(label_)), shear_box(std::move(shear_box_)), command(std::move(command_)) {}
  TriaxialSpec spec;
  uint64_t seed = 0;
  std::string label;  // e.g. "N=1000 seed=3", for logs and study membership
  // Set: a direct shear test of the spec's grains (`demcal shear-box`) instead of a triaxial one,
  // stored under the key `demcal shear-box --db` gives it; command is the shear-box command that
  // reproduces it, recorded in its summary. MPI workers and batch shards run it as they run a triaxial one.
  std::optional<ShearBoxOptions> shear_box;
  std::string command;
};
// The text a run is stored and keyed under: the spec's canonical TOML, and a shear box's
// [shear_box] table after it. One place, for `demcal run`, `demcal shear-box`, studies and batches.
std::string stored_spec_toml(const TriaxialSpec& spec, const ShearBoxOptions* shear_box = nullptr);
// The registry key of a run: that text, the seed and the physics id.
std::string run_key_for(const TriaxialSpec& spec, const ShearBoxOptions* shear_box, uint64_t seed, const std::string& physics_id);
// The registry key of a task (run_key_for of its spec, [shear_box] table and seed).
std::string task_run_key(const ReplicaTask& task, const std::string& physics_id);
// What a worker rank or batch shard is sent for a task.
WireTask wire_task(const ReplicaTask& task, int threads_per_run);

struct ReplicaOutcome {
  StoredRun run;
  bool from_cache = false;
  // False for a run whose worker threw (out of memory, a bug): run.outcome is then failed with
  // the exception's text, the row is not stored and has no curve file, and a rerun simulates it again.
  bool stored = true;
};

// What a worker's simulation gives back: a triaxial result, or a shear box's.
struct TaskRun {
  TriaxialResult triaxial;
  std::optional<ShearBoxResult> shear;
};
// Simulates one task on the engine (what the thread-pool workers call by default).
TaskRun simulate_task(const ReplicaTask& task, int threads_per_run);
using TaskRunner = std::function<TaskRun(const ReplicaTask& task, int threads_per_run)>;

// "" when every run was stored; else one sentence naming how many were not and the first reason,
// for a command to print after its study.
std::string unstored_runs_note(const std::vector<ReplicaOutcome>& outcomes);

struct ReplicationLog {
  std::function<void(const std::string&)> line;                 // one message per event (cache hits, done runs)
  std::function<void(size_t done, size_t total, double eta_s)> progress;  // may be empty
};

// Seeds of replica r: first_seed + r (each run derives all its streams from its seed).
std::vector<uint64_t> replica_seeds(uint64_t first_seed, int replicas);

// Runs every task not yet stored, stores it, adds every task to the study. A run whose worker
// throws is that run's failure (ReplicaOutcome::stored false) and the study goes on; a run that
// cannot be stored, or a spec that cannot give a sample, stops it with an exception. runner: what
// the thread-pool workers simulate with (MPI worker ranks always run the engine).
std::vector<ReplicaOutcome> run_replicas(const std::vector<ReplicaTask>& tasks, const Parallelism& parallelism, Registry& registry,
                                         long study_id, const std::string& physics_id, const ReplicationLog& log,
                                         const TaskRunner& runner = simulate_task);

// The stored run under a key, when it can be reused: of this physics id, with its curve file.
std::optional<StoredRun> find_usable_run(Registry& registry, const std::string& key, const std::string& physics_id);

// Stores one finished simulation as the single writer does: its curve file (written, then renamed
// into place), then its row. Returns the row.
StoredRun store_finished_run(Registry& registry, const TriaxialSpec& spec, uint64_t seed, const std::string& physics_id,
                             const TriaxialResult& result, const CurveMetrics& metrics);

// The same for a direct shear run: run.h5 holds its /shear_box columns and summary.json.
StoredRun store_shear_box_run(Registry& registry, const TriaxialSpec& spec, const ShearBoxOptions& options, uint64_t seed,
                              const std::string& physics_id, const ShearBoxResult& result, const std::string& command);

}  // namespace demcal
