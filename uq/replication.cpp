#include "replication.hpp"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <deque>
#include <filesystem>
#include <functional>
#include <memory>
#include <mutex>
#include <thread>

#include "mpi_dispatch.hpp"
#include "run_h5.hpp"
#include "physics_id.hpp"
#include "run_outputs.hpp"
#include "simulator.hpp"
#include "workers.hpp"

namespace demcal {

std::vector<uint64_t> replica_seeds(uint64_t first_seed, int replicas) {
  std::vector<uint64_t> s;
  for (int r = 0; r < replicas; ++r) s.push_back(first_seed + static_cast<uint64_t>(r));
  return s;
}

namespace {
// A registry row of a finished simulation (triaxial or shear box): key, spec text and what the run did.
StoredRun stored_row(const std::string& spec_toml, uint64_t seed, const std::string& physics_id, const Outcome& outcome,
                     long particles, long steps, double wall_seconds, std::string summary) {
  StoredRun r;
  r.key = run_key(spec_toml, seed, physics_id);
  r.spec_toml = spec_toml;
  r.physics_id = physics_id;
  r.seed = seed;
  r.particles = particles;
  r.outcome = outcome;
  r.steps = steps;
  r.wall_seconds = wall_seconds;
  r.summary_json = std::move(summary);
  r.curve_file = "curves/" + r.key + ".h5";
  return r;
}

// The stored form of one finished triaxial simulation.
StoredRun make_stored_run(const TriaxialSpec& spec, uint64_t seed, const std::string& physics_id,
                          const TriaxialResult& result, const CurveMetrics& m) {
  StoredRun r = stored_row(spec.canonical_toml, seed, physics_id, result.outcome, static_cast<long>(result.particles),
                           result.compression_steps + result.shear_steps, result.wall_seconds, summary_json(result, m, seed));
  r.scalars = run_scalars(result, m);
  return r;
}

}  // namespace

std::optional<StoredRun> find_usable_run(Registry& registry, const std::string& key, const std::string& physics_id) {
  auto stored = registry.find_run(key);
  // A stored row whose curve file went missing is simulated again rather than trusted. A row of
  // other physics under this key (the key includes the physics id, so only an edited database has
  // one) is not trusted either.
  if (stored && stored->physics_id == physics_id && std::filesystem::exists(registry.curve_path(key))) return stored;
  return std::nullopt;
}

StoredRun store_finished_run(Registry& registry, const TriaxialSpec& spec, uint64_t seed, const std::string& physics_id,
                             const TriaxialResult& result, const CurveMetrics& metrics) {
  StoredRun run = make_stored_run(spec, seed, physics_id, result, metrics);
  write_run_h5(registry.curve_path(run.key),
               RunFile{run.spec_toml, run.seed, run.outcome, run.summary_json, physics_id, result.curve, run.scalars, {}, {}});
  registry.store_run(run);
  return run;
}

std::string stored_spec_toml(const TriaxialSpec& spec, const ShearBoxOptions* shear_box) {
  return shear_box ? spec.canonical_toml + shear_box_canonical_toml(*shear_box) : spec.canonical_toml;
}

std::string run_key_for(const TriaxialSpec& spec, const ShearBoxOptions* shear_box, uint64_t seed, const std::string& physics_id) {
  return run_key(stored_spec_toml(spec, shear_box), seed, physics_id);
}

std::string task_run_key(const ReplicaTask& t, const std::string& physics_id) {
  return run_key_for(t.spec, t.shear_box ? &*t.shear_box : nullptr, t.seed, physics_id);
}

WireTask wire_task(const ReplicaTask& t, int threads_per_run) {
  return {t.spec.canonical_toml, t.spec.source, t.seed, threads_per_run, t.shear_box, t.shear_box ? t.command : ""};
}

StoredRun store_shear_box_run(Registry& registry, const TriaxialSpec& spec, const ShearBoxOptions& options, uint64_t seed,
                              const std::string& physics_id, const ShearBoxResult& r, const std::string& command) {
  StoredRun run = stored_row(stored_spec_toml(spec, &options), seed, physics_id, r.outcome,
                             static_cast<long>(r.grains), r.consolidation_steps + r.shear_steps, r.wall_seconds,
                             shear_summary_json(r, options, seed, command));
  write_run_h5(registry.curve_path(run.key), RunFile{run.spec_toml, seed, r.outcome, run.summary_json, physics_id, {}, RunScalars{}, {},
                                                     r.ok() ? shear_columns(r.curve) : ShearColumns{}});
  registry.store_run(run);
  return run;
}

TaskRun simulate_task(const ReplicaTask& t, int threads_per_run) {
  TaskRun r;
  if (t.shear_box) r.shear = run_shear_box(t.spec, *t.shear_box, t.seed, {}, threads_per_run);
  else r.triaxial = simulate_triaxial(t.spec, t.seed, task_run_key(t, kPhysicsId), {}, threads_per_run);
  return r;
}

std::string unstored_runs_note(const std::vector<ReplicaOutcome>& outcomes) {
  long n = 0;
  std::string first;
  for (const ReplicaOutcome& o : outcomes)
    if (!o.stored && n++ == 0) first = o.run.outcome.reason;
  if (n == 0) return "";
  return std::to_string(n) + (n == 1 ? " run" : " runs") + " ended in an error and " + (n == 1 ? "was" : "were") +
         " not stored (the first: " + first + "); rerun the same command to simulate " + (n == 1 ? "it" : "them") + " again";
}

namespace {
struct Finished {
  size_t task;
  TriaxialResult result;
  std::optional<ShearBoxResult> shear;  // a shear-box task's result (result then unused)
  CurveMetrics metrics;
  std::string error;  // an exception in the worker (out of memory, a bug): the run is not stored
  bool skipped = false;  // the study was stopping when the worker reached it
  const Outcome& outcome() const { return shear ? shear->outcome : result.outcome; }
};
}  // namespace

std::vector<ReplicaOutcome> run_replicas(const std::vector<ReplicaTask>& tasks, const Parallelism& parallelism, Registry& registry,
                                         long study_id, const std::string& physics_id, const ReplicationLog& log,
                                         const TaskRunner& runner) {
  std::vector<ReplicaOutcome> out(tasks.size());
  std::vector<size_t> todo;
  for (size_t i = 0; i < tasks.size(); ++i) {
    const std::string key = task_run_key(tasks[i], physics_id);
    auto stored = find_usable_run(registry, key, physics_id);
    if (stored) {
      out[i] = {*stored, true};
      registry.add_to_study(study_id, key, tasks[i].label);
      if (log.line) log.line("cached: " + tasks[i].label + " (run " + key + "), not simulated");
    } else {
      todo.push_back(i);
    }
  }
  if (todo.empty()) return out;
  // Longest first, so that no long run starts last while the other workers idle (a run's cost
  // grows with its particles and its shearing steps); results are placed by task, so order only
  // changes the wall time.
  auto cost = [&](size_t i) {
    const TriaxialSpec& s = tasks[i].spec;
    if (const auto& b = tasks[i].shear_box) return static_cast<double>(s.particles) * b->final_shear_strain * b->length_m / b->shear_speed_m_s;
    return static_cast<double>(s.particles) * s.final_axial_strain / s.strain_rate_per_s;
  };
  std::stable_sort(todo.begin(), todo.end(), [&](size_t a, size_t b) { return cost(a) > cost(b); });

  std::atomic<bool> stopping{false};
  std::function<Finished()> next_finished;  // blocks until a run comes back; once per task
  std::unique_ptr<MpiDispatch> mpi;
  std::vector<std::thread> pool;
  std::mutex mu;
  std::condition_variable cv;
  std::deque<Finished> done_queue;
  if (mpi_workers() > 0) {
    // Under mpirun: the runs go to the worker ranks; this process only stores them.
    std::vector<WireTask> wire;
    for (size_t i : todo) wire.push_back(wire_task(tasks[i], parallelism.threads_per_run));
    mpi = std::make_unique<MpiDispatch>(std::move(wire));
    next_finished = [&] {
      MpiDispatch::Returned r = mpi->next(stopping);
      Finished f{todo[r.task], std::move(r.result.result), std::move(r.result.shear), {},
                 r.skipped ? "" : unusable_result_reason(r.result, physics_id), r.skipped};
      if (f.error.empty() && !f.shear && f.result.ok()) f.metrics = curve_metrics(f.result.curve);
      return f;
    };
  } else {
    // Workers never throw: whatever happens to a run comes to the writer as a Finished.
    pool = start_workers(todo.size(), runs_at_once(parallelism), [&](size_t k) {
      Finished f{todo[k], {}, std::nullopt, {}, {}, false};
      if (stopping) {
        f.skipped = true;
      } else {
        try {
          TaskRun r = runner(tasks[todo[k]], parallelism.threads_per_run);
          f.shear = std::move(r.shear);
          f.result = std::move(r.triaxial);
          if (!f.shear && f.result.ok()) f.metrics = curve_metrics(f.result.curve);
        } catch (const std::exception& e) {
          f.error = e.what();
        } catch (...) {
          f.error = "unknown exception";
        }
      }
      {
        std::lock_guard<std::mutex> lock(mu);
        done_queue.push_back(std::move(f));
      }
      cv.notify_one();
    });
    next_finished = [&] {
      std::unique_lock<std::mutex> lock(mu);
      cv.wait(lock, [&] { return !done_queue.empty(); });
      Finished f = std::move(done_queue.front());
      done_queue.pop_front();
      return f;
    };
  }

  // The single writer: curve file first (atomic rename), then the row, so a kill never leaves a
  // row without its curve. A run that cannot be stored stops the study cleanly: the workers finish
  // what they hold, nothing more starts, and what was committed stays.
  std::string bad_input, store_error;
  long stored_now = 0;
  const auto t0 = std::chrono::steady_clock::now();
  for (size_t received = 0; received < todo.size(); ++received) {
    Finished f = next_finished();
    if (f.skipped) continue;
    const ReplicaTask& t = tasks[f.task];
    if (f.outcome().status == RunStatus::bad_input) {
      if (bad_input.empty()) bad_input = t.label + ": " + f.outcome().reason;
      stopping = true;
      continue;
    }
    if (!f.error.empty()) {
      // Not stored: an exception says nothing of the physics, so the cache must not keep it.
      StoredRun& run = out[f.task].run;
      run.key = task_run_key(t, physics_id);
      run.spec_toml = stored_spec_toml(t.spec, t.shear_box ? &*t.shear_box : nullptr);
      run.physics_id = physics_id;
      run.seed = t.seed;
      run.particles = static_cast<long>(t.spec.particles);
      run.outcome = Outcome::failed("error in the run of " + t.label + ": " + f.error + " (not stored)");
      out[f.task].stored = false;
      if (log.line) log.line("error: " + t.label + ": " + f.error + " (not stored; a rerun simulates it again)");
      continue;
    }
    if (!store_error.empty()) continue;
    try {
      StoredRun run = f.shear ? store_shear_box_run(registry, t.spec, *t.shear_box, t.seed, physics_id, *f.shear, t.command)
                              : store_finished_run(registry, t.spec, t.seed, physics_id, f.result, f.metrics);
      registry.add_to_study(study_id, run.key, t.label);
      out[f.task] = {run, false};
      ++stored_now;
      if (log.line) log.line("done: " + t.label + " " + run.outcome.text());
    } catch (const std::exception& e) {
      store_error = t.label + ": " + e.what();
      stopping = true;
      continue;
    }
    if (log.progress) {
      const double el = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      log.progress(received + 1, todo.size(), el / (received + 1) * (todo.size() - received - 1));
    }
  }
  for (auto& th : pool) th.join();
  const std::string kept = " (" + std::to_string(stored_now) + " runs stored before it are kept; rerun the same command to "
                           "simulate only what is missing)";
  if (!bad_input.empty()) throw SpecError(bad_input + kept);
  if (!store_error.empty()) throw std::runtime_error("could not store run " + store_error + "; stopped" + kept);
  return out;
}

}  // namespace demcal
