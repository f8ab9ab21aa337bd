// demcal replicate, cov-study and sweep: studies of many runs of one spec.
#include "commands.hpp"

#include <CLI/CLI.hpp>
#include <fmt/format.h>
#include <nlohmann/json.hpp>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>

#include "calibration.hpp"
#include "calibrate_bayes.hpp"
#include "calibration_report.hpp"
#include "clump_template.hpp"
#include "density.hpp"
#include "heap.hpp"
#include "batch.hpp"
#include "heap_report.hpp"
#include "shear_box.hpp"
#include "shear_box_report.hpp"
#include "mpi_dispatch.hpp"
#include "physics_id.hpp"
#include "prediction.hpp"
#include "condition_emulator.hpp"
#include "prediction_report.hpp"
#include "model_comparison.hpp"
#include "model_comparison_report.hpp"
#include "curve_metrics.hpp"
#include "study_table.hpp"
#include "fabric_report.hpp"
#include "grain_generator.hpp"
#include "registry.hpp"
#include "replication.hpp"
#include "report.hpp"
#include "run_h5.hpp"
#include "run_outputs.hpp"
#include "spec.hpp"
#include "study.hpp"
#include "sweep.hpp"
#include "sweep_report.hpp"
#include "triaxial.hpp"

namespace fs = std::filesystem;

namespace demcal::cli {

namespace {

// A study whose outputs are written but which holds a run that ended in an error (not stored):
// say so, and exit 1 so that a script sees the study is not complete.
int finish_study(const std::vector<ReplicaOutcome>& outcomes) {
  const std::string note = unstored_runs_note(outcomes);
  if (note.empty()) return 0;
  std::fprintf(stderr, "error: %s\n", note.c_str());
  return 1;
}

}  // namespace

namespace {

// The study's output folder, made; its database path, defaulted beside it.
void make_output_folder(StudyOptions& o) {
  std::error_code ec;
  fs::create_directories(o.out_dir, ec);
  if (ec) throw SpecError(o.out_dir + ": cannot create the output folder: " + ec.message());
  if (o.db_path.empty()) o.db_path = default_db(o.out_dir);
}

ReplicationLog study_log(bool quiet) {
  ReplicationLog log;
  log.line = [quiet](const std::string& m) {
    if (!quiet) std::fprintf(stderr, "%s\n", m.c_str());
  };
  if (isatty(fileno(stderr)))
    log.progress = [](size_t done, size_t total, double eta) {
      std::fprintf(stderr, "runs %zu of %zu done, about %.0f s left\n", done, total, eta);
    };
  return log;
}

}  // namespace

int study_command(const std::string& kind, StudyOptions o, const std::string& command) {
  std::vector<Override> overrides;
  for (const std::string& s : o.sets) overrides.push_back(parse_override(s));
  const TriaxialSpec base = load_spec(o.spec_path, overrides);  // throws SpecError before anything runs
  refuse_relative_density(base);
  const StudyDefaults d = load_study_defaults(o.spec_path);
  if (o.seeds == 0) o.seeds = d.seeds;
  if (o.seeds < 2) throw SpecError("--seeds: expected at least 2 replicas (or study.seeds in " + o.spec_path + ")");
  if (kind == "cov-study") {
    if (o.sizes.empty()) o.sizes = d.sizes;
    if (o.sizes.empty()) throw SpecError("--sizes: expected particle counts, e.g. --sizes 500,1000 (or study.sizes in " + o.spec_path + ")");
    std::sort(o.sizes.begin(), o.sizes.end());
    o.sizes.erase(std::unique(o.sizes.begin(), o.sizes.end()), o.sizes.end());
    if (o.threshold < 0) o.threshold = d.threshold;
    if (!(o.threshold > 0 && o.threshold < 1)) throw SpecError("--threshold: expected a number in (0, 1)");
    if (o.quantities.empty()) o.quantities = d.quantities;
    for (const auto& q : o.quantities)
      if (std::find(kStudyQuantities.begin(), kStudyQuantities.end(), q) == kStudyQuantities.end())
        throw SpecError("--quantities: unknown quantity '" + q + "' (expected one of " + study_quantity_names() + ")");
  }
  // Every task's spec is validated before anything runs.
  std::vector<ReplicaTask> tasks;
  const std::vector<long> sizes = kind == "cov-study" ? o.sizes : std::vector<long>{base.particles};
  for (long n : sizes) {
    std::vector<Override> with_n = overrides;
    with_n.push_back({"sample.particles", std::to_string(n)});
    const TriaxialSpec spec = load_spec(o.spec_path, with_n);
    for (uint64_t seed : replica_seeds(o.first_seed, o.seeds))
      tasks.push_back({spec, seed, "N=" + std::to_string(n) + " seed=" + std::to_string(seed)});
  }
  make_output_folder(o);
  Registry registry(o.db_path);
  note_stale_runs(registry);
  if (!o.plan_dir.empty()) {
    const size_t n = write_plan(o.plan_dir, tasks, registry, kPhysicsId, o.threads_per_run);
    std::fprintf(stderr,
                 "plan: %zu of %zu runs are missing from %s; their tasks are in %s/plan.tsv. Run the shards, e.g.\n"
                 "  sbatch --array=0-%zu demcal worker %s --shards %zu --index '$SLURM_ARRAY_TASK_ID'\n"
                 "then `demcal ingest %s --db %s`, then this command again without --plan for the outputs.\n",
                 n, tasks.size(), o.db_path.c_str(), o.plan_dir.c_str(), std::max<size_t>(n, 1) - 1, o.plan_dir.c_str(),
                 std::max<size_t>(n, 1), o.plan_dir.c_str(), o.db_path.c_str());
    return 0;
  }
  const long study_id = registry.ensure_study(kind, fs::absolute(o.out_dir).string(), command);
  std::fprintf(stderr, "demcal %s %s: %zu runs (%zu sizes x %d seeds), database %s\n", DEMCAL_VERSION, kind.c_str(),
               tasks.size(), sizes.size(), o.seeds, o.db_path.c_str());

  const auto outcomes = run_replicas(tasks, {o.threads, o.threads_per_run}, registry, study_id, kPhysicsId, study_log(o.quiet));
  std::vector<StoredRun> runs;
  long cached = 0;
  for (const auto& r : outcomes) runs.push_back(r.run), cached += r.from_cache;
  std::fprintf(stderr, "%zu runs: %ld from the database, %zu simulated\n", runs.size(), cached, runs.size() - cached);

  const StudyInfo info{kind, command, o.spec_path, kPhysicsId, o.db_path, o.threshold, o.quantities};
  write_study_file(o.out_dir, info, runs);
  const auto critical = write_study_outputs(o.out_dir, info, runs, registry);
  if (kind == "cov-study")
    std::printf("critical N: %s\n", critical ? std::to_string(*critical).c_str() : "none of the tested sizes");
  std::printf("report: %s\n", (fs::path(o.out_dir) / "report.md").c_str());
  return finish_study(outcomes);
}

namespace {

// The values of a sweep axis, checked: a spec key, a non-empty list without repeats, no --set of it.
SweepAxis sweep_axis(const std::string& flag, const std::string& key, const std::vector<std::string>& values,
                     const std::vector<std::string>& sets) {
  if (spec_key_kind(key).empty())
    throw SpecError(flag + " " + key + ": not a spec key (expected section.key, e.g. fouling.vci; `demcal keys` lists them)");
  if (values.empty()) throw SpecError(flag + " " + key + ": no values (give them as a list, e.g. --values 0,0.1,0.2)");
  for (size_t i = 0; i < values.size(); ++i)
    for (size_t j = 0; j < i; ++j)
      if (values[i] == values[j]) throw SpecError(flag + " " + key + ": the value " + values[i] + " is listed twice");
  for (const std::string& set : sets)
    if (set.rfind(key + "=", 0) == 0) throw SpecError("--set " + set + ": the key is swept; drop the --set or the sweep of " + key);
  return {key, values};
}

// --with KEY=v1,v2,...: a key whose values go one by one with --key's.
LinkedKey linked_key(const std::string& text, const std::vector<SweepAxis>& axes, const std::vector<std::string>& sets) {
  const size_t eq = text.find('=');
  if (eq == std::string::npos || eq == 0)
    throw SpecError("--with " + text + ": expected KEY=v1,v2,... (one value per --values), e.g. --with material.friction_deg=45,42.8");
  LinkedKey l{text.substr(0, eq), {}};
  std::string rest = text.substr(eq + 1);
  for (size_t start = 0;;) {
    const size_t comma = rest.find(',', start);
    l.values.push_back(rest.substr(start, comma - start));
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  if (spec_key_kind(l.key).empty())
    throw SpecError("--with " + l.key + ": not a spec key (expected section.key, e.g. material.friction_deg; `demcal keys` lists them)");
  for (const SweepAxis& a : axes) {
    if (a.key == l.key) throw SpecError("--with " + l.key + ": the key is already swept");
    for (const LinkedKey& o : a.linked)
      if (o.key == l.key) throw SpecError("--with " + l.key + ": given twice");
  }
  if (l.values.size() != axes.front().values.size())
    throw SpecError(fmt::format("--with {}: {} values for the {} of --key {}", l.key, l.values.size(), axes.front().values.size(),
                                axes.front().key));
  for (const std::string& set : sets)
    if (set.rfind(l.key + "=", 0) == 0) throw SpecError("--set " + set + ": the key moves with --key (--with); drop one of them");
  return l;
}

}  // namespace

int sweep_command(SweepOptions so, const std::string& command) {
  StudyOptions& o = so.study;
  std::vector<Override> overrides;
  for (const std::string& s : o.sets) overrides.push_back(parse_override(s));
  if (so.key.empty()) throw SpecError("--key: expected the spec key to sweep, e.g. --key fouling.vci");
  std::vector<SweepAxis> axes{sweep_axis("--key", so.key, so.values, o.sets)};
  if (!so.key2.empty() || !so.values2.empty()) {
    if (so.key2 == so.key) throw SpecError("--key2 " + so.key2 + ": the same key as --key");
    axes.push_back(sweep_axis("--key2", so.key2, so.values2, o.sets));
  }
  for (const std::string& w : so.with) axes.front().linked.push_back(linked_key(w, axes, o.sets));
  if (o.seeds < 2) throw SpecError("--seeds: expected at least 2 replicas per point");
  // Every point's spec is validated before anything runs.
  const size_t points = sweep_point_count(axes);
  std::vector<ReplicaTask> tasks;
  std::vector<size_t> point_of_task;
  struct DensityPoint {
    size_t point;
    std::vector<Override> overrides;
    std::string label;
  };
  std::vector<DensityPoint> density_points;  // resolved once the database is open
  for (size_t p = 0; p < points; ++p) {
    std::vector<Override> with_point = overrides;
    std::string label;
    const std::vector<std::string> values = sweep_point_values(axes, p);
    for (size_t a = 0; a < axes.size(); ++a) label += (a ? " " : "") + axes[a].key + "=" + values[a];
    for (const auto& [key, value] : sweep_point_settings(axes, p)) with_point.push_back({key, value});
    TriaxialSpec spec;
    try {
      spec = load_spec(o.spec_path, with_point);
    } catch (const SpecError& e) {
      throw SpecError("sweep point " + label + ": " + e.what());
    }
    const uint64_t first = so.unpaired ? o.first_seed + p * static_cast<uint64_t>(o.seeds) : o.first_seed;
    for (uint64_t seed : replica_seeds(first, o.seeds)) {
      tasks.push_back({spec, seed, label + " seed=" + std::to_string(seed)});
      point_of_task.push_back(p);
    }
    if (spec.relative_density > 0) density_points.push_back({p, with_point, label});
  }
  make_output_folder(o);
  Registry registry(o.db_path);
  note_stale_runs(registry);
  std::vector<SweepDensity> densities;
  for (const DensityPoint& dp : density_points) {
    const size_t first_task = dp.point * static_cast<size_t>(o.seeds);
    std::vector<uint64_t> seeds;
    for (int k = 0; k < o.seeds; ++k) seeds.push_back(tasks[first_task + k].seed);
    SweepDensity d;
    const TriaxialSpec resolved = resolve_relative_density(o.spec_path, dp.overrides, seeds, o.threads, registry, d);
    d.point = dp.point;
    if (!o.quiet)
      std::fprintf(stderr, "density: %s: e_min %.4f e_max %.4f, Dr %.2f at phi_iso %.2f deg (e %.4f; %d compressions, %d from the database)\n",
                   dp.label.c_str(), d.e_min.mean, d.e_max.mean, d.relative_density, d.phi_iso_deg, d.e_reached.mean,
                   d.compressions, d.reused);
    for (int k = 0; k < o.seeds; ++k) tasks[first_task + k].spec = resolved;
    densities.push_back(d);
  }
  if (!o.plan_dir.empty()) {
    const size_t n = write_plan(o.plan_dir, tasks, registry, kPhysicsId, o.threads_per_run);
    std::fprintf(stderr, "plan: %zu of %zu runs are missing from %s; their tasks are in %s/plan.tsv (demcal worker, demcal ingest)\n",
                 n, tasks.size(), o.db_path.c_str(), o.plan_dir.c_str());
    return 0;
  }
  const long study_id = registry.ensure_study("sweep", fs::absolute(o.out_dir).string(), command);
  std::fprintf(stderr, "demcal %s sweep: %zu runs (%zu points x %d seeds, %s), database %s\n", DEMCAL_VERSION, tasks.size(), points,
               o.seeds, so.unpaired ? "unpaired" : "paired", o.db_path.c_str());
  const auto outcomes = run_replicas(tasks, {o.threads, o.threads_per_run}, registry, study_id, kPhysicsId, study_log(o.quiet));
  std::vector<SweepRun> runs;
  long cached = 0;
  for (size_t k = 0; k < outcomes.size(); ++k) runs.push_back({point_of_task[k], outcomes[k].run}), cached += outcomes[k].from_cache;
  std::fprintf(stderr, "%zu runs: %ld from the database, %zu simulated\n", runs.size(), cached, runs.size() - cached);
  const SweepInfo info{command, o.spec_path, kPhysicsId, o.db_path, axes, o.seeds, !so.unpaired, densities};
  write_sweep_outputs(o.out_dir, info, runs, registry);
  std::printf("report: %s\n", (fs::path(o.out_dir) / "report.md").c_str());
  return finish_study(outcomes);
}

}  // namespace demcal::cli
