#pragma once
// Batch mode, for clusters without long MPI jobs (design/SCALE.md 4): a study's missing runs
// become a task table in a plan folder; any number of independent jobs (a Slurm array, `xargs -P`)
// run its shards, each run's result written to its own file atomically; then one process, the
// database's single writer, ingests the results. Rerunning the study command then finds every run
// stored and writes its outputs. Calibration has no batch mode: its next runs depend on the last.
//
// The plan folder: plan.tsv (index, run key, seed, label; one line per task), tasks/<index>.task
// (run_message.hpp's task bytes), results/<index>.result (its result bytes; a killed worker may
// leave a <index>.result.tmp.* beside, which is never read).
#include <string>
#include <vector>

#include "registry.hpp"
#include "replication.hpp"

namespace demcal {

// Writes the plan of the tasks not yet stored (a run folder's earlier plan is replaced). Returns
// how many tasks it holds.
size_t write_plan(const std::string& dir, const std::vector<ReplicaTask>& tasks, Registry& registry,
                  const std::string& physics_id, int threads_per_run);

struct ShardSummary {
  size_t ran = 0, already_done = 0;  // already_done: a result file was there (a resubmitted shard)
};
// Runs the plan's tasks whose index % shards == index, each to results/<index>.result (written as
// .tmp, then renamed). A task that throws is recorded in its result as an error. Opens no database.
ShardSummary run_plan_shard(const std::string& dir, int index, int shards);

struct IngestSummary {
  size_t stored = 0, already_stored = 0, missing = 0, errors = 0;
  std::string missing_indices;  // "3 7 12", for resubmission
  std::string first_error;
};
// Stores every result of the plan not yet in the registry (curve file, then row, as a study does).
IngestSummary ingest_plan(const std::string& dir, Registry& registry, const std::string& physics_id);

}  // namespace demcal
