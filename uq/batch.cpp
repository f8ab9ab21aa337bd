#include "batch.hpp"

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <sstream>
#include <stdexcept>

#include "curve_metrics.hpp"
#include "run_outputs.hpp"
#include "run_message.hpp"

namespace demcal {

namespace fs = std::filesystem;

namespace {

std::vector<char> read_bytes(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error(path.string() + ": cannot read");
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

// Written beside under a name of its own, then renamed: a reader never sees half a file, and two
// workers of a resubmitted shard never write into one.
void write_bytes_atomically(const fs::path& path, const std::vector<char>& bytes) {
  write_text_atomically(path.string(), std::string(bytes.begin(), bytes.end()));
}

fs::path task_path(const fs::path& dir, size_t index) { return dir / "tasks" / (std::to_string(index) + ".task"); }
fs::path result_path(const fs::path& dir, size_t index) { return dir / "results" / (std::to_string(index) + ".result"); }

// The task count, from plan.tsv (header plus one line per task).
size_t plan_size(const fs::path& dir) {
  std::ifstream in(dir / "plan.tsv");
  if (!in) throw SpecError((dir / "plan.tsv").string() + ": no plan here (make one with a study command's --plan DIR)");
  std::string line;
  size_t lines = 0;
  while (std::getline(in, line)) lines += !line.empty();
  if (lines == 0) throw SpecError((dir / "plan.tsv").string() + ": empty (expected a header line)");
  return lines - 1;
}

}  // namespace

size_t write_plan(const std::string& dir_text, const std::vector<ReplicaTask>& tasks, Registry& registry,
                  const std::string& physics_id, int threads_per_run) {
  const fs::path dir(dir_text);
  fs::remove_all(dir / "tasks");
  fs::remove_all(dir / "results");
  fs::create_directories(dir / "tasks");
  fs::create_directories(dir / "results");
  std::ostringstream table;
  table << "index\trun_key\tseed\tlabel\n";
  size_t n = 0;
  for (const ReplicaTask& t : tasks) {
    const std::string key = task_run_key(t, physics_id);
    if (find_usable_run(registry, key, physics_id)) continue;
    write_bytes_atomically(task_path(dir, n), encode_task(wire_task(t, threads_per_run)));
    table << n << "\t" << key << "\t" << t.seed << "\t" << t.label << "\n";
    ++n;
  }
  const std::string text = table.str();
  write_bytes_atomically(dir / "plan.tsv", std::vector<char>(text.begin(), text.end()));
  return n;
}

ShardSummary run_plan_shard(const std::string& dir_text, int index, int shards) {
  if (shards < 1 || index < 0 || index >= shards)
    throw SpecError("--index " + std::to_string(index) + " --shards " + std::to_string(shards) + ": expected 0 <= index < shards");
  const fs::path dir(dir_text);
  const size_t n = plan_size(dir);
  ShardSummary s;
  for (size_t i = static_cast<size_t>(index); i < n; i += static_cast<size_t>(shards)) {
    if (fs::exists(result_path(dir, i))) {
      ++s.already_done;
      continue;
    }
    WireResult r;
    try {
      r = run_wire_task(decode_task(read_bytes(task_path(dir, i))));
    } catch (const std::exception& e) {
      r.error = task_path(dir, i).string() + ": " + e.what();
    }
    write_bytes_atomically(result_path(dir, i), encode_result(r));
    ++s.ran;
  }
  return s;
}

IngestSummary ingest_plan(const std::string& dir_text, Registry& registry, const std::string& physics_id) {
  const fs::path dir(dir_text);
  const size_t n = plan_size(dir);
  IngestSummary s;
  for (size_t i = 0; i < n; ++i) {
    if (!fs::exists(result_path(dir, i))) {
      ++s.missing;
      if (!s.missing_indices.empty()) s.missing_indices += ' ';
      s.missing_indices += std::to_string(i);
      continue;
    }
    const WireTask task = decode_task(read_bytes(task_path(dir, i)));
    WireResult r = decode_result(read_bytes(result_path(dir, i)));
    if (const std::string why = unusable_result_reason(r, physics_id); !why.empty()) {
      if (s.errors++ == 0) s.first_error = "task " + std::to_string(i) + ": " + why;
      continue;
    }
    // The spec as the study read it: the same canonical text, so the same key.
    const TriaxialSpec spec = parse_spec(task.spec_toml, task.spec_source);
    if (spec.canonical_toml != task.spec_toml)
      throw SpecError(task_path(dir, i).string() + ": its spec " + task.spec_source + " now reads differently (changed since the plan)");
    const ReplicaTask as_run{spec, task.seed, "", task.shear_box, task.command};
    if (find_usable_run(registry, task_run_key(as_run, physics_id), physics_id)) {
      ++s.already_stored;
      continue;
    }
    if (r.outcome().status == RunStatus::bad_input) {  // a sample the spec cannot give: never stored
      if (s.errors++ == 0) s.first_error = "task " + std::to_string(i) + ": " + r.outcome().reason;
      continue;
    }
    if (task.shear_box.has_value() != r.shear.has_value()) {  // a result file from another plan
      if (s.errors++ == 0) s.first_error = result_path(dir, i).string() + ": the result is not of its task's protocol (triaxial or shear box)";
      continue;
    }
    if (r.shear) {
      store_shear_box_run(registry, spec, *task.shear_box, task.seed, physics_id, *r.shear, task.command);
    } else {
      const CurveMetrics metrics = r.result.ok() ? curve_metrics(r.result.curve) : CurveMetrics{};
      store_finished_run(registry, spec, task.seed, physics_id, r.result, metrics);
    }
    ++s.stored;
  }
  return s;
}

}  // namespace demcal
