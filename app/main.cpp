// demcal command line. Exit status: 0 done, 2 bad input (spec, flags, files), 3 the run failed
// numerically (its summary.json says why), 1 anything else.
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
using namespace demcal;

namespace {

constexpr int kExitBadInput = 2;
constexpr int kExitRunFailed = 3;
// A study step that failed numerically (not the input's fault): exit 3 with its reason.
struct RunFailure : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// Progress on a terminal only: one line rewritten in place, at most a few times a second, written
// by `line` (without its newline); none in CI or under a pipe.
ProgressFn throttled_progress(std::function<void(const Progress&)> line) {
  if (!isatty(fileno(stderr))) return {};
  auto last = std::make_shared<std::chrono::steady_clock::time_point>();
  return [last, line](const Progress& p) {
    auto now = std::chrono::steady_clock::now();
    if (now - *last < std::chrono::milliseconds(250)) return;
    *last = now;
    std::fprintf(stderr, "\r\033[K");
    line(p);
    std::fflush(stderr);
  };
}

ProgressFn terminal_progress() {
  return throttled_progress([](const Progress& p) {
    if (std::string(p.phase) != "shearing")
      std::fprintf(stderr, "%-11s step %9ld  unbalanced %.3g  %.3g steps/s", p.phase, p.step, p.unbalanced, p.steps_per_s);
    else
      std::fprintf(stderr, "%-11s step %9ld  eps_a %6.3f %%  q %9.1f Pa  %.3g steps/s  %4.0f s left", p.phase, p.step,
                   100.0 * p.axial_strain, p.q_pa, p.steps_per_s, p.seconds_left);
  });
}

// A database may hold runs of other physics: say so once, since none of them will be reused.
void note_stale_runs(Registry& registry) {
  const long stale = registry.stale_runs(kPhysicsId);
  if (stale > 0)
    std::fprintf(stderr, "note: %s holds %ld runs made by other physics than %s; they are kept but never reused (demcal db %s lists them)\n",
                 registry.path().c_str(), stale, kPhysicsId, registry.path().c_str());
}

// demcal db FILE: what a run database holds, per physics id, and whether SQLite finds it intact.
int db_command(const std::string& path) {
  if (!fs::exists(path)) throw SpecError(path + ": no such run database");
  Registry registry(path);
  std::printf("database: %s\nphysics id of this build: %s\n", path.c_str(), kPhysicsId);
  for (const auto& [id, n] : registry.runs_by_physics_id())
    std::printf("  %-24s %8ld runs%s\n", id.c_str(), n, id == kPhysicsId ? "" : "  (stale: never reused by this build)");
  const std::string check = registry.integrity_check();
  std::printf("integrity_check: %s\n", check.c_str());
  return check == "ok" ? 0 : 1;
}

// --threads-per-run 0 (the default of a single run): every core for a sample of at least
// kThreadedRunParticles spheres, one below it, where a step is too short to share
// (bench/RESULTS.md, "Threads inside one run").
constexpr long kThreadedRunParticles = 2000;
int engine_threads(int threads_per_run, long particles) {
  if (threads_per_run > 0) return threads_per_run;
  return particles >= kThreadedRunParticles ? resolve_threads(0) : 1;
}

// The commands that run a spec as given cannot take a relative-density target.
void refuse_relative_density(const TriaxialSpec& spec) {
  const std::string why = relative_density_refusal(spec);
  if (!why.empty()) throw SpecError(why);
}

// With --db the run is looked up in (and stored into) the run registry; without it a single run
// always simulates, so that benchmarks and quick checks never read a cached result.

// fabric_step > 0 (`--fabric`): snapshots of the contact network every fabric_step of axial strain
// (reports/fabric_report.hpp); the run then always simulates, since stored runs keep no contacts.
int run_command(const std::string& spec_path, uint64_t seed, const std::vector<std::string>& sets, const std::string& out_dir,
                const std::string& db_path, int threads_per_run, double fabric_step, bool no_plot) {
  std::vector<Override> overrides;
  for (const std::string& s : sets) overrides.push_back(parse_override(s));
  const TriaxialSpec spec = load_spec(spec_path, overrides);  // throws SpecError before anything runs
  refuse_relative_density(spec);
  if (fabric_step > spec.final_axial_strain)
    throw SpecError("--fabric " + std::to_string(fabric_step) + ": expected a strain step up to triaxial.final_axial_strain (" +
                    std::to_string(spec.final_axial_strain) + ")");
  std::error_code ec;
  const bool out_existed = fs::exists(out_dir);
  fs::create_directories(out_dir, ec);
  if (ec) throw SpecError(out_dir + ": cannot create the output folder: " + ec.message());

  const int threads = engine_threads(threads_per_run, spec.particles);
  std::fprintf(stderr, "demcal %s (%s): triaxial test, %ld particles, seed %llu, %d engine thread%s, spec %s\n", DEMCAL_VERSION,
               kPhysicsId, spec.particles, static_cast<unsigned long long>(seed), threads, threads == 1 ? "" : "s", spec_path.c_str());
  const fs::path dir(out_dir);
  std::unique_ptr<Registry> registry;
  const std::string key = run_key(spec.canonical_toml, seed, kPhysicsId);
  if (!db_path.empty()) {
    registry = std::make_unique<Registry>(db_path);
    note_stale_runs(*registry);
    if (auto stored = registry->find_run(key);
        fabric_step == 0 && stored && stored->physics_id == kPhysicsId && fs::exists(registry->curve_path(key))) {
      RunFile f = read_run_h5(registry->curve_path(key));
      f.scalars = stored->scalars;  // curve files of older builds carry no /scalars
      std::fprintf(stderr, "cached: run %s is stored in %s, not simulated\n", key.c_str(), db_path.c_str());
      fs::remove(dir / "curve.csv", ec);
      if (stored->outcome.ok()) write_curve_csv((dir / "curve.csv").string(), f.curve);
      write_run_h5((dir / "run.h5").string(), f);
      write_text_atomically((dir / "summary.json").string(), stored->summary_json);
      std::fprintf(stderr, "status: %s\n", stored->outcome.text().c_str());
      std::printf("curve: %s\nsummary: %s\nrun: %s\n", (dir / "curve.csv").c_str(), (dir / "summary.json").c_str(),
                  (dir / "run.h5").c_str());
      return stored->outcome.ok() ? 0 : kExitRunFailed;
    }
  }
  ProgressFn progress = terminal_progress();
  FabricRecorder fabric(fabric_step, FabricOptions{.fine_radius_below_m = fine_radius_threshold_m(spec)});
  TriaxialResult result = run_triaxial(spec, seed, progress, threads, fabric_step > 0 ? fabric.observer() : ShearObserver{});
  if (progress) std::fprintf(stderr, "\r\033[K");
  if (result.outcome.status == RunStatus::bad_input) {  // nothing written, and no empty folder left behind
    if (!out_existed) fs::remove(out_dir, ec);
    throw SpecError(result.outcome.reason);
  }
  for (const std::string& w : result.warnings) std::fprintf(stderr, "warning: %s\n", w.c_str());

  const CurveMetrics metrics = result.ok() ? curve_metrics(result.curve) : CurveMetrics{};
  const std::string summary = summary_json(result, metrics, seed);
  fs::remove(dir / "curve.csv", ec);  // a failed rerun must not leave an older run's curve behind
  if (result.ok()) write_curve_csv((dir / "curve.csv").string(), result.curve);
  RunFile file{spec.canonical_toml, seed, result.outcome, summary, kPhysicsId, result.curve, run_scalars(result, metrics), {}, {}};
  for (const char* f : {"fabric.csv", "fabric_rose.csv", "force_distribution.csv", "fabric.gp", "anisotropy.svg", "rose.svg", "forces.svg"})
    fs::remove(dir / f, ec);  // no older run's fabric beside this run
  std::vector<std::string> fabric_files;
  if (fabric_step > 0 && result.ok()) {
    RunFile with_fabric = file;
    with_fabric.fabric = fabric_columns(fabric.records());
    write_run_h5((dir / "run.h5").string(), with_fabric);
    fabric_files = write_fabric_outputs(dir.string(), fabric, !no_plot);
  } else {
    write_run_h5((dir / "run.h5").string(), file);
  }
  write_text_atomically((dir / "summary.json").string(), summary);
  if (registry) {
    const StoredRun run = make_stored_run(spec, seed, kPhysicsId, result, metrics);
    write_run_h5(registry->curve_path(run.key), file);
    registry->store_run(run);
  }

  if (!result.ok()) {
    std::fprintf(stderr, "status: %s\nsummary: %s\n", result.outcome.text().c_str(), (dir / "summary.json").c_str());
    return kExitRunFailed;
  }
  std::fprintf(stderr, "e0 %.4f  q_peak %.1f Pa at eps_a %.4f  phi_peak %.2f deg  E0 %.4g Pa  q_ult %.4g Pa  E50 %.4g Pa\n",
               result.e0, metrics.q_peak_pa, metrics.axial_strain_at_peak, metrics.phi_peak_deg, metrics.fit.E0_pa,
               metrics.fit.q_ult_pa, metrics.E50_pa);
  std::fprintf(stderr, "%ld steps (%ld compression, %ld shearing) in %.1f s, %.3g particle-steps/s\n",
               result.compression_steps + result.shear_steps, result.compression_steps, result.shear_steps,
               result.wall_seconds,
               // every sphere, fines included, as summary.json counts them
               static_cast<double>(result.particles + result.fines) * (result.compression_steps + result.shear_steps) /
                   result.wall_seconds);
  std::printf("curve: %s\nsummary: %s\nrun: %s\n", (dir / "curve.csv").c_str(), (dir / "summary.json").c_str(),
              (dir / "run.h5").c_str());
  if (!fabric_files.empty()) {
    std::fprintf(stderr, "fabric: %zu snapshots; at the last, a %.3f a_n %.3f a_t %.3f: (2/5)(a + a_n + 3/2 a_t) = %.3f, q/p %.3f\n",
                 fabric.records().size(), fabric.records().back().snapshot.all.a_scalar,
                 fabric.records().back().snapshot.all.an_scalar, fabric.records().back().snapshot.all.at_scalar,
                 fabric.records().back().snapshot.all.rb_q_over_p, fabric.records().back().row.q_pa / fabric.records().back().row.p_pa);
    for (const std::string& f : fabric_files) std::printf("fabric: %s\n", f.c_str());
  }
  return 0;
}

std::string shell_quote(const std::string& s) {
  if (!s.empty() && s.find_first_not_of("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789_-./=:,@%+") ==
                        std::string::npos)
    return s;
  std::string q = "'";
  for (char c : s) q += (c == '\'') ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

std::string command_line(int argc, char** argv) {
  std::string c;
  for (int i = 0; i < argc; ++i) c += (i ? " " : "") + shell_quote(argv[i]);
  return c;
}

struct StudyOptions {
  std::string spec_path = DEMCAL_DEFAULT_SPEC;
  std::vector<std::string> sets;
  std::string out_dir;
  std::string db_path;   // default: demcal.sqlite in the output folder's parent
  int threads = 0;
  int threads_per_run = 1;
  int seeds = 0;
  uint64_t first_seed = 1;
  std::vector<long> sizes;
  double threshold = -1;
  std::vector<std::string> quantities;
  bool quiet = false;
  std::string plan_dir;  // batch mode: write the missing runs as a plan instead of simulating
};

std::string default_db(const std::string& out_dir) {
  return (fs::absolute(out_dir).parent_path() / "demcal.sqlite").string();
}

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
    if (o.quantities.empty()) o.quantities = {"E0_pa", "q_ult_pa"};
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
  return 0;
}

struct SweepOptions {
  StudyOptions study;
  std::string key, key2;
  std::vector<std::string> values, values2;
  std::vector<std::string> with;  // KEY=v1,v2,...: moves with --key
  bool unpaired = false;
};

// A point with triaxial.relative_density > 0: the compaction friction that gives it over these
// seeds (calibrate-density's search on the spec without the target, so that every Dr of one sample
// shares the e_min and e_max compressions), and the spec at that friction without the target.
// A search that fails ends the command as a failed run.
TriaxialSpec resolve_relative_density(const std::string& spec_path, std::vector<Override> overrides,
                                      const std::vector<uint64_t>& seeds, int threads, Registry& registry, SweepDensity& out) {
  out.relative_density = load_spec(spec_path, overrides).relative_density;
  overrides.push_back({"triaxial.relative_density", "0"});
  const TriaxialSpec base = load_spec(spec_path, overrides);
  const DensityResult r = target_density(base, {-1, out.relative_density}, seeds, threads, 0.1, &registry, kPhysicsId);
  if (!r.outcome.ok())
    throw RunFailure(fmt::format("{}: triaxial.relative_density = {}: {}", spec_path, out.relative_density, r.outcome.text()));
  out.e_min = r.e_min, out.e_max = r.e_max, out.e_reached = r.e_reached;
  out.target_void_ratio = r.target_void_ratio, out.phi_iso_deg = r.phi_iso_deg;
  out.compressions = r.compressions, out.reused = r.reused;
  overrides.push_back({"triaxial.compaction_friction_deg", fmt::format("{:.17g}", r.phi_iso_deg)});
  return load_spec(spec_path, overrides);
}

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
  return 0;
}

int report_command(const std::string& dir) {
  const StudyFile f = read_study_file(dir);
  Registry registry(f.info.db_path);
  std::vector<StoredRun> runs;
  for (const std::string& key : f.run_keys) {
    auto r = registry.find_run(key);
    if (!r) throw std::runtime_error(f.info.db_path + ": run " + key + " of the study in " + dir + " is not stored");
    runs.push_back(*r);
  }
  write_study_outputs(dir, f.info, runs, registry);
  std::printf("report: %s\n", (fs::path(dir) / "report.md").c_str());
  return 0;
}

// A spec that names triaxial.relative_density (calibrate, predict): the overrides that replace it by
// the compaction friction giving it, found as `demcal calibrate-density` finds it (its default seeds
// 1 to 3, so that both share their stored compressions). The density search runs at the spec's own
// parameter values: the packing depends on the compaction friction, hardly on the calibrated ones.
constexpr uint64_t kDensityFirstSeed = 1;
constexpr int kDensitySeeds = 3;
std::vector<Override> density_overrides(const std::string& spec_path, std::vector<Override> overrides, int threads, Registry& registry,
                                        SweepDensity* found) {
  SweepDensity d;
  resolve_relative_density(spec_path, overrides, replica_seeds(kDensityFirstSeed, kDensitySeeds), threads, registry, d);
  std::fprintf(stderr, "relative density %.3g: e_min %.4f, e_max %.4f, target e %.4f, compaction friction %.3f deg (e reached %.4f)\n",
               d.relative_density, d.e_min.mean, d.e_max.mean, d.target_void_ratio, d.phi_iso_deg, d.e_reached.mean);
  overrides.push_back({"triaxial.relative_density", "0"});
  overrides.push_back({"triaxial.compaction_friction_deg", fmt::format("{:.17g}", d.phi_iso_deg)});
  if (found) *found = d;
  return overrides;
}

// Targets that carry their own state (FILE@P@e0=E, [calibration] void_ratio): each gets the
// compaction friction that reaches it, over calibrate-density's default seeds (so that both share
// their stored compressions), before any run. A state out of the spec's reach is bad input.
void log_line(const std::string& m) { std::fprintf(stderr, "%s\n", m.c_str()); }
std::string resolve_states(CalibrationProblem& problem, int threads, Registry& registry) {
  return target_states_markdown(
      resolve_target_states(problem, replica_seeds(kDensityFirstSeed, kDensitySeeds), threads, registry, kPhysicsId, log_line));
}

struct CalibrateOptions {
  std::string spec_path = DEMCAL_DEFAULT_CALIBRATION_SPEC;
  std::vector<std::string> params, targets, sets;
  int seeds = 0;                // 0: [calibration] seeds, else 3
  uint64_t first_seed = 1001;  // away from the seeds that study commands start at
  long budget = 0;              // 0: [calibration] budget, else 60
  double target_replicas = 0;   // 0: [calibration] target_replicas, else 1
  int threads = 0;
  int threads_per_run = 1;
  std::string db_path, out_dir = "out/calibrate";
  std::string method;         // empty: [calibration] method, else bayes
  int replicates = 0;         // bayes; 0: [calibration] replicates, else 20
  BayesCommandOptions bayes;  // --method bayes only
};

int calibrate_command(const CalibrateOptions& o, const std::string& command) {
  CalibrationProblem problem;
  problem.spec_path = o.spec_path;
  for (const std::string& s : o.sets) problem.overrides.push_back(parse_override(s));
  if (o.seeds < 0 || o.budget < 0) throw SpecError("--seeds and --budget: expected positive integers");
  const CalibrationMethod flag = o.method.empty() ? CalibrationMethod::not_given : parse_calibration_method(o.method, "--method " + o.method);
  // Flags win over the spec's [calibration] table, item by item.
  const CalibrationTable table = load_calibration_table(o.spec_path);
  const CalibrationMethod method = flag != CalibrationMethod::not_given ? flag
                                   : table.method != CalibrationMethod::not_given ? table.method : CalibrationMethod::bayes;
  const bool bayes = method == CalibrationMethod::bayes;
  if (bayes && o.seeds > 0) throw SpecError("--seeds: for --method least-squares; the Bayesian method measures the noise with --replicates");
  if (!bayes && o.replicates > 0) throw SpecError("--replicates: for --method bayes; least squares uses --seeds");
  if (o.replicates < 0) throw SpecError("--replicates: expected a positive integer");
  for (const std::string& p : o.params) problem.parameters.push_back(parse_parameter(p));
  if (o.params.empty()) problem.parameters = table.parameters;
  for (const std::string& t : o.targets) problem.targets.push_back(read_lab_target(t));
  if (o.targets.empty()) problem.targets = table.targets;
  const int seeds = o.seeds > 0 ? o.seeds : (table.seeds > 0 ? table.seeds : 3);
  const long budget = o.budget > 0 ? o.budget : (table.budget > 0 ? table.budget : 60);
  problem.seeds = replica_seeds(o.first_seed, seeds);
  if (o.target_replicas != 0 && !(o.target_replicas >= 1)) throw SpecError("--target-replicas: expected a number >= 1");
  problem.target_replicas = o.target_replicas > 0 ? o.target_replicas : (table.target_replicas > 0 ? table.target_replicas : 1);
  const double relative_density = load_spec(o.spec_path, problem.overrides).relative_density;
  check_problem(problem);  // everything is validated before the first simulation
  const long per_eval = static_cast<long>(problem.seeds.size() * problem.targets.size());
  const long min_evals = 2 + static_cast<long>(problem.parameters.size());  // two, and the uncertainty's Jacobian
  if (!bayes && budget < min_evals * per_eval)
    throw SpecError("--budget: " + std::to_string(budget) + " simulations do not buy " + std::to_string(min_evals) +
                    " evaluations (two, and one per parameter for the uncertainty) of " + std::to_string(per_eval) +
                    " simulations each");
  BayesCommandOptions b = o.bayes;
  if (bayes) {
    b.first_seed = o.first_seed, b.parallelism = {o.threads, o.threads_per_run}, b.out_dir = o.out_dir, b.command = command;
    b.replicates = o.replicates > 0 ? o.replicates : (table.replicates > 0 ? table.replicates : 20);
    // A budget (flag or [calibration]) caps the runs; each run simulates every target once.
    const long given = o.budget > 0 ? o.budget : table.budget;
    b.max_runs = given > 0 ? (b.emulate_conditions ? given : given / static_cast<long>(problem.targets.size())) : 0;
    bayes_options(problem, b);  // bad options are bad input, found before anything is created
  }
  std::error_code ec;
  fs::create_directories(o.out_dir, ec);
  if (ec) throw SpecError(o.out_dir + ": cannot create the output folder: " + ec.message());
  Registry registry(o.db_path.empty() ? default_db(o.out_dir) : o.db_path);
  note_stale_runs(registry);
  if (relative_density > 0) problem.overrides = density_overrides(o.spec_path, problem.overrides, o.threads, registry, nullptr);
  const std::string states_md = resolve_states(problem, o.threads, registry);
  b.target_states_md = states_md;
  if (bayes) return calibrate_bayes(problem, registry, b);
  std::fprintf(stderr, "demcal %s calibrate: %zu parameters, %zu targets, %d replicas, budget %ld simulations, database %s\n",
               DEMCAL_VERSION, problem.parameters.size(), problem.targets.size(), seeds, budget, registry.path().c_str());
  Objective objective(problem, registry, {o.threads, o.threads_per_run}, kPhysicsId,
                      [](const std::string& m) { std::fprintf(stderr, "%s\n", m.c_str()); });
  const bool tty = isatty(fileno(stderr));
  auto progress = [&](size_t k, size_t max, const Evaluation& e, const Evaluation& best) {
    std::string p;
    for (size_t i = 0; i < e.parameters.size(); ++i) p += fmt::format(" {}={:.5g}", problem.parameters[i].name, e.parameters[i]);
    if (tty || k == max) std::fprintf(stderr, "evaluation %zu of %zu:%s objective %.4g (best %.4g)\n", k, max, p.c_str(), e.objective, best.objective);
  };
  const CalibrationResult result = calibrate(objective, problem, budget, progress);
  const fs::path dir(o.out_dir);
  write_text_atomically((dir / "evaluations.csv").string(), evaluations_csv(problem, result));
  ParameterUncertainty unc = parameter_uncertainty(objective, problem, result.evaluations[result.best].parameters);
  mark_unconverged(result, unc);
  if (!unc.ok) std::fprintf(stderr, "standard errors not available: %s\n", unc.message.c_str());
  const long simulated = objective.simulations_run();  // the optimisers' and the covariance's
  write_text_atomically((dir / "best.json").string(), best_json(problem, result, simulated, unc));
  std::fprintf(stderr, "%zu evaluations, %ld simulations run (the rest from the database); %s\n", result.evaluations.size(),
               simulated, result.status.c_str());

  // The report's fit curves: the best point again (all its runs are stored, so nothing is simulated).
  const Evaluation& best = result.evaluations[result.best];
  objective.evaluate(best.parameters);
  CalibrationReport rep;
  rep.command = command, rep.spec_path = o.spec_path, rep.physics_id = kPhysicsId;
  rep.target_states_md = states_md;
  rep.db_path = registry.path(), rep.status = result.status;
  for (const Parameter& p : problem.parameters) rep.parameter_names.push_back(p.name);
  rep.best = best.parameters;
  const std::vector<double> none(problem.parameters.size(), NAN);
  rep.standard_errors = unc.ok ? unc.standard_errors : none;
  rep.packing_standard_errors = unc.ok ? unc.packing_standard_errors : none;
  rep.interval_halfwidths = unc.ok ? unc.interval_halfwidths : none;
  for (const Identification& id : unc.identification) rep.not_identified.push_back(id.not_identified);
  for (size_t i = 0; i < unc.identification.size(); ++i)
    if (!unc.identified(i))
      std::fprintf(stderr, "warning: %s %s\n", problem.parameters[i].name.c_str(), unc.identification[i].text().c_str());
  rep.replicas = seeds, rep.target_replicas = problem.target_replicas;
  rep.correlation = unc.correlation;
  rep.uncertainty_note = unc.ok ? "available" : "not available: " + unc.message;
  rep.objective = best.objective, rep.objective_replica_sd = best.replica_sd, rep.simulations = simulated;
  for (const Evaluation& e : result.evaluations) rep.objective_history.push_back(e.objective);
  rep.stages = result.stages;
  if (best.feasible)
    for (size_t t = 0; t < problem.targets.size(); ++t)
      rep.targets.push_back({problem.targets[t].path, problem.targets[t].confining_pa, problem.targets[t].axial_strain,
                             problem.targets[t].q_pa, objective.last_replica_q()[t], problem.targets[t].volumetric_strain,
                             objective.last_replica_ev()[t], problem.targets[t].shear_box});
  write_calibration_report(o.out_dir, rep);
  std::printf("best: %s\nevaluations: %s\nreport: %s\n", (dir / "best.json").c_str(), (dir / "evaluations.csv").c_str(),
              (dir / "report.md").c_str());
  return 0;
}

struct DensityOptions {
  std::string spec_path = DEMCAL_DEFAULT_SPEC;
  std::vector<std::string> sets;
  double void_ratio = -1, relative_density = -1;
  int seeds = 3;
  uint64_t first_seed = 1;
  int threads = 0;
  std::string db_path, out_dir = "out/density";
};

int density_command(const DensityOptions& o) {
  std::vector<Override> overrides;
  for (const std::string& s : o.sets) overrides.push_back(parse_override(s));
  // The spec's triaxial.relative_density is the target when no flag gives one; the search runs on
  // the spec without it, as a sweep's does, so both share their stored compressions.
  double relative_density = o.relative_density;
  const double spec_target = load_spec(o.spec_path, overrides).relative_density;
  if (o.void_ratio < 0 && relative_density < 0 && spec_target > 0) relative_density = spec_target;
  overrides.push_back({"triaxial.relative_density", "0"});
  const TriaxialSpec spec = load_spec(o.spec_path, overrides);
  if ((o.void_ratio >= 0) == (relative_density >= 0))
    throw SpecError("calibrate-density: give exactly one of --void-ratio E or --relative-density DR (or set triaxial.relative_density in the spec)");
  if (o.void_ratio >= 0 && !(o.void_ratio > 0)) throw SpecError("--void-ratio: expected a void ratio > 0");
  if (relative_density >= 0 && !(relative_density <= 1))
    throw SpecError("--relative-density: expected a fraction in [0, 1], e.g. 0.5 for Dr = 50 %");
  if (o.seeds < 1) throw SpecError("--seeds: expected at least 1 replica");
  std::error_code ec;
  fs::create_directories(o.out_dir, ec);
  if (ec) throw SpecError(o.out_dir + ": cannot create the output folder: " + ec.message());
  Registry registry(o.db_path.empty() ? default_db(o.out_dir) : o.db_path);
  note_stale_runs(registry);
  std::fprintf(stderr, "demcal %s calibrate-density: %ld particles, %d replicas, database %s\n", DEMCAL_VERSION,
               spec.particles, o.seeds, registry.path().c_str());
  const DensityResult r = target_density(spec, {o.void_ratio, relative_density}, replica_seeds(o.first_seed, o.seeds),
                                         o.threads, 0.1, &registry, kPhysicsId);
  const fs::path file = fs::path(o.out_dir) / "density.json";
  write_text_atomically(file.string(), density_json(r));
  std::fprintf(stderr, "e_min %.4f  e_max %.4f  target %.4f  phi_iso %.2f deg  e reached %.4f +- %.4f  (%d compressions, %d from the database)  %s\n",
               r.e_min.mean, r.e_max.mean, r.target_void_ratio, r.phi_iso_deg, r.e_reached.mean, r.e_reached.halfwidth95,
               r.compressions, r.reused, r.outcome.text().c_str());
  std::printf("density: %s\n", file.c_str());
  return r.outcome.ok() ? 0 : kExitRunFailed;
}

// demcal predict: DEM runs at draws of a calibration's posterior on targets it did not see, and the
// predictive band's coverage of each measured curve (calibrate/prediction.hpp).
struct PredictOptions {
  std::string spec_path, posterior;
  std::vector<std::string> targets, sets;
  int runs = 10;
  uint64_t first_seed = 1001;
  int threads = 0, threads_per_run = 1;
  std::string db_path, out_dir = "out/predict";
};

constexpr long kPredictSeedIndex = 1000000;  // as the calibration's own predictive runs

// Model variants, each calibrated and predicted on the same tests, ranked on the held-out ones.
int compare_models_command(const std::vector<std::string>& flags, const std::string& out_dir, const std::string& command) {
  std::vector<ModelVariant> variants;
  for (const std::string& f : flags) variants.push_back(parse_model_variant(f));
  const std::vector<VariantScore> scores = compare_models(variants);  // everything read before anything is written
  std::error_code ec;
  fs::create_directories(out_dir, ec);
  if (ec) throw SpecError(out_dir + ": cannot create the output folder: " + ec.message());
  ModelComparisonReport rep;
  rep.command = command, rep.misfit_z = kMisfitZ;
  for (const VariantScore& v : scores) {
    ComparedVariant c;
    c.name = v.variant.name, c.calibration_dir = v.variant.calibration_dir, c.prediction_dir = v.variant.prediction_dir;
    c.rank = v.rank, c.mean_rank = v.mean_rank, c.fit_p = v.fit_p, c.model_error = v.model_error, c.converged = v.converged;
    c.dem_runs = v.dem_runs;
    for (const SummaryMisfit& m : v.misfits)
      if (std::abs(m.z) > kMisfitZ) c.misfit_names.push_back(m.name), c.misfit_z.push_back(m.z);
    c.q_coverage = v.q_coverage, c.ev_coverage = v.ev_coverage, c.q_score = v.q_score, c.ev_score = v.ev_score;
    for (const HeldOutScore& t : v.tests)
      c.tests.push_back({t.target, t.confining_pa, t.points, t.q_coverage, t.ev_coverage, t.q_score, t.ev_score, t.q_peak_error, t.ev_end_error});
    rep.variants.push_back(std::move(c));
  }
  write_model_comparison_report(out_dir, rep);
  for (const VariantScore& v : scores)
    std::printf("%d. %s: interval score q %.4g, eps_v %.4g; band holds %.0f %% of q points, %.0f %% of eps_v points; fit p %.2g%s\n", v.rank,
                v.variant.name.c_str(), v.q_score, v.ev_score, 100 * v.q_coverage, 100 * v.ev_coverage, v.fit_p,
                v.model_error ? " (model error)" : "");
  std::printf("report: %s\n", (fs::path(out_dir) / "report.md").c_str());
  return 0;
}

// The emulators' rows as the report prints them.
std::vector<EmulatedTargetRow> emulated_report_rows(const ConditionEmulator& e, const std::vector<LabCurve>& targets,
                                                    const std::vector<EmulatedTarget>& rows) {
  std::vector<EmulatedTargetRow> out;
  for (size_t t = 0; t < rows.size(); ++t) {
    EmulatedTargetRow r;
    r.file = targets[t].path, r.extrapolated = rows[t].extrapolated;
    for (size_t i = 0; i < e.conditions.names.size(); ++i) {
      const std::string& n = e.conditions.names[i];
      const double v = rows[t].conditions[i];
      r.conditions += (i ? ", " : "") + (n == "confining_pa" ? fmt::format("{:g} kPa", v / 1e3) : fmt::format("{} {:.4g}", n == "void_ratio" ? "e0" : "Dr", v));
    }
    for (const EmulatedSummary& s : rows[t].summaries) r.summaries.push_back({s.name, s.lab, s.q05, s.q50, s.q95, s.dem_runs, s.dem_inside});
    out.push_back(std::move(r));
  }
  return out;
}

nlohmann::ordered_json emulated_json(const ConditionEmulator& e, const std::vector<LabCurve>& targets, const std::vector<EmulatedTarget>& rows) {
  nlohmann::ordered_json a = nlohmann::ordered_json::array();
  for (size_t t = 0; t < rows.size(); ++t) {
    nlohmann::ordered_json r{{"target", targets[t].path}, {"extrapolated", rows[t].extrapolated}};
    for (size_t i = 0; i < e.conditions.names.size(); ++i) r[e.conditions.names[i]] = rows[t].conditions[i];
    nlohmann::ordered_json ss = nlohmann::ordered_json::array();
    for (const EmulatedSummary& s : rows[t].summaries)
      ss.push_back({{"summary", s.name}, {"lab", s.lab}, {"q05", s.q05}, {"q50", s.q50}, {"q95", s.q95}, {"dem_runs", s.dem_runs},
                    {"dem_inside", s.dem_inside}});
    r["summaries"] = ss;
    a.push_back(r);
  }
  return a;
}

// `demcal predict --runs 0` on a calibration over conditions: its emulators alone, no DEM run.
int emulator_prediction(const PredictOptions& o, const std::string& command, const CalibrationProblem& problem,
                        const ConditionEmulator& emulator, const std::string& posterior_path) {
  const std::vector<EmulatedTarget> rows = emulated_targets(emulator, problem.targets, {}, o.first_seed);
  std::error_code ec;
  fs::create_directories(o.out_dir, ec);
  if (ec) throw SpecError(o.out_dir + ": cannot create the output folder: " + ec.message());
  const fs::path dir(o.out_dir);
  write_text_atomically((dir / "emulated.csv").string(), emulated_csv(emulator, problem.targets, rows));
  nlohmann::ordered_json j{{"posterior", posterior_path}, {"emulators", emulator.path}, {"spec", o.spec_path}, {"physics_id", kPhysicsId},
                           {"command", command}, {"simulations", 0}};
  j["emulated"] = emulated_json(emulator, problem.targets, rows);
  write_text_atomically((dir / "prediction.json").string(), j.dump(2) + "\n");
  PredictionReport rep;
  rep.command = command, rep.spec_path = o.spec_path, rep.physics_id = kPhysicsId, rep.posterior_path = posterior_path;
  rep.emulator_path = emulator.path, rep.emulated = emulated_report_rows(emulator, problem.targets, rows);
  write_prediction_report(o.out_dir, rep);
  for (size_t t = 0; t < rows.size(); ++t) {
    int in = 0;
    for (const EmulatedSummary& s : rows[t].summaries) in += s.lab >= s.q05 && s.lab <= s.q95;
    std::fprintf(stderr, "%s: the lab's value inside the emulators' 90 %% interval for %d of %zu summaries%s\n", problem.targets[t].path.c_str(), in,
                 rows[t].summaries.size(), rows[t].extrapolated ? " (extrapolated)" : "");
  }
  std::printf("prediction: %s\nemulated: %s\nreport: %s\n", (dir / "prediction.json").c_str(), (dir / "emulated.csv").c_str(),
              (dir / "report.md").c_str());
  return 0;
}

int predict_command(const PredictOptions& o, const std::string& command) {
  const PosteriorDraws draws = read_posterior_samples(o.posterior);
  // A calibration over conditions leaves its emulators beside the posterior: they predict each
  // target at its own conditions, and the DEM runs check them (or are left out with --runs 0).
  const ConditionEmulator emulator = read_condition_emulator(o.posterior);
  const bool emulated = !emulator.summaries.empty();
  if (o.runs == 1 || o.runs < 0 || (o.runs == 0 && !emulated))
    throw SpecError(emulated ? "--runs: expected 0 (the emulators alone) or at least 2 DEM runs for a band"
                             : "--runs: expected at least 2 runs for a band (0 only with a calibration's emulators.json)");
  if (emulated) {
    std::vector<std::string> names;
    for (const Parameter& p : emulator.parameters) names.push_back(p.name);
    if (names != draws.names)
      throw SpecError(emulator.path + ": its parameters (" + fmt::format("{}", fmt::join(names, " ")) + ") are not the columns of " + draws.path);
  }
  CalibrationProblem problem;
  problem.spec_path = o.spec_path;
  for (const std::string& s : o.sets) problem.overrides.push_back(parse_override(s));
  for (const std::string& n : draws.names) {
    if (spec_key_kind(n).empty()) throw SpecError(draws.path + ": column " + n + " is not a spec key (see `demcal keys`)");
    for (const Override& ov : problem.overrides)
      if (ov.key == n) throw SpecError("--set " + n + ": the posterior gives this parameter; it cannot also be set");
    problem.parameters.push_back({n, 0, 0, false});
  }
  for (const std::string& t : o.targets) problem.targets.push_back(read_lab_target(t));
  if (problem.targets.empty()) problem.targets = load_calibration_table(o.spec_path).targets;
  if (problem.targets.empty()) throw SpecError(o.spec_path + ": no target curves (give --target FILE@CONFINING_PA)");
  if (emulated)
    for (const LabCurve& t : problem.targets) target_unit_conditions(emulator, t);  // a target the emulators cannot read is bad input
  const std::vector<std::vector<double>> points = interleaved_picks(draws.chains, o.runs);
  if (o.runs > 0 && points.size() < 2) throw SpecError(draws.path + ": fewer than 2 posterior draws");
  if (o.runs == 0) return emulator_prediction(o, command, problem, emulator, draws.path);
  // Every run's spec is built before anything is created: a bad key or value is bad input.
  const double relative_density = load_spec(o.spec_path, problem.overrides).relative_density;
  for (const std::vector<double>& x : points)
    for (const LabCurve& t : problem.targets) target_task(problem, x, t, 0, "");
  std::error_code ec;
  fs::create_directories(o.out_dir, ec);
  if (ec) throw SpecError(o.out_dir + ": cannot create the output folder: " + ec.message());
  Registry registry(o.db_path.empty() ? default_db(o.out_dir) : o.db_path);
  note_stale_runs(registry);
  PredictionReport rep;
  if (relative_density > 0) {
    SweepDensity d;
    problem.overrides = density_overrides(o.spec_path, problem.overrides, o.threads, registry, &d);
    rep.has_density = true;
    rep.density = {d.relative_density, d.e_min.mean, d.e_max.mean, d.target_void_ratio, d.phi_iso_deg, d.e_reached.mean};
  }
  rep.target_states_md = resolve_states(problem, o.threads, registry);
  std::fprintf(stderr, "demcal %s predict: %zu draws of %s, %zu targets, database %s\n", DEMCAL_VERSION, points.size(),
               draws.path.c_str(), problem.targets.size(), registry.path().c_str());
  DemSimulator sim(problem, o.first_seed, registry, {o.threads, o.threads_per_run}, kPhysicsId, "prediction");
  if (isatty(fileno(stderr)))
    sim.set_progress([](size_t done, size_t total, double eta) {
      std::fprintf(stderr, "\r\033[K  runs %zu of %zu, %.0f s left", done, total, eta);
      if (done == total) std::fprintf(stderr, "\r\033[K");
      std::fflush(stderr);
    });
  std::vector<RunRequest> requests;
  for (size_t k = 0; k < points.size(); ++k) requests.push_back({{}, kPredictSeedIndex + static_cast<long>(k), "predict"});
  const std::vector<RunResult> results = sim.run_at(requests, points);
  std::vector<DemSimulator::RunCurves> usable;
  for (size_t k = 0; k < results.size(); ++k) {
    if (results[k].ok) usable.push_back(sim.curves().at(requests[k].seed_index));
    rep.draw_status.push_back(results[k].status);
  }
  const std::vector<PredictiveBand> bands = predictive_bands(problem, usable);
  const fs::path dir(o.out_dir);
  std::vector<std::vector<double>> dem_summaries;
  for (const RunResult& r : results) dem_summaries.push_back(r.summaries);
  const std::vector<EmulatedTarget> emulated_rows =
      emulated ? emulated_targets(emulator, problem.targets, dem_summaries, o.first_seed) : std::vector<EmulatedTarget>{};
  if (emulated) write_text_atomically((dir / "emulated.csv").string(), emulated_csv(emulator, problem.targets, emulated_rows));
  write_text_atomically((dir / "predictive.csv").string(), predictive_csv(problem, bands));
  nlohmann::ordered_json j;
  j["posterior"] = draws.path;
  j["spec"] = o.spec_path;
  j["physics_id"] = kPhysicsId;
  j["command"] = command;
  if (rep.has_density)
    j["density"] = {{"relative_density", rep.density.relative_density}, {"e_min", rep.density.e_min}, {"e_max", rep.density.e_max},
                    {"target_void_ratio", rep.density.target_void_ratio}, {"compaction_friction_deg", rep.density.phi_iso_deg},
                    {"e_reached", rep.density.e_reached}};
  nlohmann::ordered_json runs = nlohmann::ordered_json::array();
  for (size_t k = 0; k < points.size(); ++k) {
    nlohmann::ordered_json r;
    for (size_t p = 0; p < draws.names.size(); ++p) r[draws.names[p]] = points[k][p];
    r["status"] = results[k].status;
    if (auto it = sim.curves().find(requests[k].seed_index); it != sim.curves().end()) r["seeds"] = it->second.seeds, r["run_keys"] = it->second.keys;
    runs.push_back(r);
  }
  j["runs"] = runs;
  nlohmann::ordered_json targets = nlohmann::ordered_json::array();
  for (size_t t = 0; t < bands.size(); ++t) {
    const LabCurve& lab = problem.targets[t];
    targets.push_back({{"target", lab.path}, {"confining_pa", lab.confining_pa}, {"runs", bands[t].runs},
                       {"q_coverage_90", bands[t].q_coverage},
                       {"ev_coverage_90", std::isfinite(bands[t].ev_coverage) ? nlohmann::ordered_json(bands[t].ev_coverage) : nlohmann::ordered_json()}});
    rep.bands.push_back({lab.path, lab.confining_pa, lab.axial_strain, lab.q_pa, bands[t].q05, bands[t].q50, bands[t].q95,
                         lab.volumetric_strain, bands[t].ev05, bands[t].ev50, bands[t].ev95, bands[t].q_coverage,
                         bands[t].ev_coverage, bands[t].runs, lab.shear_box});
  }
  j["targets"] = targets;
  if (emulated) j["emulated"] = emulated_json(emulator, problem.targets, emulated_rows);
  j["simulations"] = sim.simulations_run() + sim.simulations_cached();
  j["simulated_now"] = sim.simulations_run();
  write_text_atomically((dir / "prediction.json").string(), j.dump(2) + "\n");
  rep.command = command, rep.spec_path = o.spec_path, rep.physics_id = kPhysicsId, rep.db_path = registry.path();
  rep.posterior_path = draws.path, rep.parameter_names = draws.names, rep.draws = points;
  rep.simulated = sim.simulations_run(), rep.cached = sim.simulations_cached();
  if (emulated) rep.emulator_path = emulator.path, rep.emulated = emulated_report_rows(emulator, problem.targets, emulated_rows);
  write_prediction_report(o.out_dir, rep);
  for (const PredictiveBand& b : bands)
    std::fprintf(stderr, "%s: the 90 %% band of %d runs covers %.0f %% of the lab q points%s\n",
                 problem.targets[&b - bands.data()].path.c_str(), b.runs, 100 * b.q_coverage,
                 std::isfinite(b.ev_coverage) ? fmt::format(" and {:.0f} % of its eps_v points", 100 * b.ev_coverage).c_str() : "");
  std::printf("prediction: %s\nbands: %s\nreport: %s\n", (dir / "prediction.json").c_str(), (dir / "predictive.csv").c_str(),
              (dir / "report.md").c_str());
  size_t ok = 0;
  for (const RunResult& r : results) ok += r.ok;
  return ok >= 2 ? 0 : kExitRunFailed;
}

// demcal shape: a clump template's union mass properties and 2-D shape indices as JSON on stdout.
// Mass properties are the rigid core's (asperities are bodies of their own); the 2-D indices are
// the whole grain's silhouette, asperities included.
int shape_command(const std::string& name, int orientations) {
  if (orientations < 2) throw SpecError("--orientations: expected at least 2");
  const ClumpTemplate t = find_clump_template(name, DEMCAL_SHAPES_DIR);
  const ClumpMassProperties m = union_mass_properties(t);
  const ProjectionIndices p = projection_indices(t, orientations);
  auto vec = [](Vec3 v) { return nlohmann::ordered_json{v.x, v.y, v.z}; };
  nlohmann::ordered_json j;
  j["template"] = t.name;
  j["spheres"] = t.radius_m.size();
  j["asperities"] = asperity_count(t);
  j["asperity_volume_m3"] = asperity_volume_m3(t);
  j["union_volume_m3"] = m.volume_m3;
  j["union_volume_error_m3"] = m.volume_error_m3;
  j["sum_of_sphere_volumes_m3"] = m.sum_of_spheres_m3;
  j["centroid_m"] = vec(m.centroid_m);
  j["principal_inertia_per_density_m5"] = {m.principal_inertia_m5[0], m.principal_inertia_m5[1], m.principal_inertia_m5[2]};
  j["principal_inertia_errors_m5"] = {m.inertia_error_m5[0], m.inertia_error_m5[1], m.inertia_error_m5[2]};
  j["principal_axes"] = {vec(m.principal_axes[0]), vec(m.principal_axes[1]), vec(m.principal_axes[2])};
  j["circularity"] = p.circularity_mean;
  j["circularity_sd"] = p.circularity_sd;
  j["axis_ratio"] = p.axis_ratio_mean;
  j["axis_ratio_sd"] = p.axis_ratio_sd;
  j["orientations"] = p.orientations;
  j["method"] = fmt::format(
      "union of spheres on {} randomly shifted voxel grids of {:.4g} m (errors: standard errors over the shifts); "
      "circularity 4 pi A / P^2 and axis ratio b/a of the equal-moment ellipse of the silhouette, mean and sd over random orientations",
      m.shifts, m.cell_m);
  std::printf("%s\n", j.dump(2).c_str());
  return 0;
}

// demcal make-grain: an angular multi-sphere grain (engine/grain_generator.hpp) written as a clump
// template CSV, with its shape against the targets as JSON on stdout.
struct GrainRequest {
  std::string out;
  double length_m = 0.0532, elongation = 0.7, flatness = 0.65, min_radius_fraction = 0.25;
  int faces = 14, spheres = 30;
  uint64_t seed = 1;
};

int make_grain_command(const GrainRequest& g) {
  if (!(g.length_m > 0)) throw SpecError("--length-m: expected a length > 0");
  if (!(g.elongation > 0 && g.elongation <= 1)) throw SpecError("--elongation: expected I/L in (0, 1]");
  if (!(g.flatness > 0 && g.flatness <= 1)) throw SpecError("--flatness: expected S/I in (0, 1]");
  if (g.faces < 0 || g.faces > 200) throw SpecError("--faces: expected 0 to 200 random faces");
  if (g.spheres < 1 || g.spheres > 200) throw SpecError("--spheres: expected 1 to 200");
  if (!(g.min_radius_fraction >= 0 && g.min_radius_fraction < 1)) throw SpecError("--min-radius-fraction: expected [0, 1)");
  const ConvexPolyhedron poly = ballast_polyhedron(g.length_m, g.elongation, g.flatness, g.faces, g.seed);
  FilledGrain fill = fill_polyhedron(poly, g.spheres, g.min_radius_fraction);
  const ClumpMassProperties m = union_mass_properties(fill.grain);
  const GrainDimensions d = clump_dimensions(fill.grain, m);
  const ProjectionIndices p = projection_indices(fill.grain, 200);
  const double rmin = *std::min_element(fill.grain.radius_m.begin(), fill.grain.radius_m.end());
  const double rmax = *std::max_element(fill.grain.radius_m.begin(), fill.grain.radius_m.end());
  const std::string command = fmt::format("demcal make-grain {} --length-m {} --elongation {} --flatness {} --faces {} --spheres {} "
                                          "--min-radius-fraction {} --seed {}",
                                          g.out, g.length_m, g.elongation, g.flatness, g.faces, g.spheres, g.min_radius_fraction, g.seed);
  std::ostringstream csv;
  csv.precision(17);
  csv << "# An angular multi-sphere grain (engine/grain_generator.hpp), made by:\n# " << command << "\n"
      << fmt::format("# {} spheres fill {:.3f} of a {}-face polyhedron L {:.4g} m, EI {:.3f}, FI {:.3f}; the clump: EI {:.3f}, FI {:.3f}\n",
                     fill.grain.radius_m.size(), fill.covered_fraction, 6 + g.faces, g.length_m, g.elongation, g.flatness,
                     d.elongation(), d.flatness())
      << "x_m,y_m,z_m,radius_m\n";
  for (size_t k = 0; k < fill.grain.radius_m.size(); ++k)
    csv << fill.grain.centre_m[k].x << "," << fill.grain.centre_m[k].y << "," << fill.grain.centre_m[k].z << "," << fill.grain.radius_m[k] << "\n";
  const fs::path parent = fs::path(g.out).parent_path();
  std::error_code ec;
  if (!parent.empty()) fs::create_directories(parent, ec);
  write_text_atomically(g.out, csv.str());
  nlohmann::ordered_json j;
  j["template"] = g.out;
  j["command"] = command;
  j["spheres"] = fill.grain.radius_m.size();
  j["radius_min_m"] = rmin;
  j["radius_max_m"] = rmax;
  j["polyhedron"] = {{"faces", 6 + g.faces}, {"long_m", g.length_m}, {"elongation", g.elongation}, {"flatness", g.flatness},
                     {"volume_m3", fill.polyhedron_volume_m3}};
  j["clump"] = {{"long_m", d.long_m}, {"intermediate_m", d.intermediate_m}, {"short_m", d.short_m}, {"elongation", d.elongation()},
                {"flatness", d.flatness()}, {"union_volume_m3", m.volume_m3}, {"covered_fraction", fill.covered_fraction},
                {"circularity_2d", p.circularity_mean}, {"axis_ratio_2d", p.axis_ratio_mean}};
  std::printf("%s\n", j.dump(2).c_str());
  return 0;
}

// demcal heap: the angle of repose of the spec's grains (experiments/heap.hpp).
int heap_command(const std::string& spec_path, uint64_t seed, const std::vector<std::string>& sets, const std::string& out_dir,
                 bool plot, int threads_per_run) {
  std::vector<Override> spec_overrides, all;
  for (const std::string& s : sets) {
    all.push_back(parse_override(s));
    if (all.back().key.rfind("heap.", 0) != 0) spec_overrides.push_back(all.back());
  }
  const TriaxialSpec spec = load_spec(spec_path, spec_overrides);
  const HeapOptions options = load_heap_options(spec_path, all);
  std::error_code ec;
  fs::create_directories(out_dir, ec);
  if (ec) throw SpecError(out_dir + ": cannot create the output folder: " + ec.message());
  std::string command = "demcal heap " + spec_path + " --seed " + std::to_string(seed);
  for (const std::string& s : sets) command += " --set " + s;
  command += " --out " + out_dir;
  std::fprintf(stderr, "demcal %s: heap test, %ld grains, seed %llu, spec %s\n", DEMCAL_VERSION, spec.particles,
               static_cast<unsigned long long>(seed), spec_path.c_str());
  const ProgressFn progress = throttled_progress([](const Progress& p) {
    std::fprintf(stderr, "%-9s step %9ld  kinetic energy / rest %.3g  %.3g steps/s", p.phase, p.step, p.unbalanced, p.steps_per_s);
  });
  const HeapResult r = run_heap(spec, options, seed, progress, engine_threads(threads_per_run, spec.particles));
  if (progress) std::fprintf(stderr, "\r\033[K");
  if (r.outcome.status == RunStatus::bad_input) throw SpecError(r.outcome.reason);  // nothing written
  write_heap_outputs(out_dir, r, command, plot);
  if (!r.ok()) {
    std::fprintf(stderr, "status: %s\n", r.outcome.text().c_str());
    return kExitRunFailed;
  }
  std::fprintf(stderr, "angle of repose %.2f +- %.2f deg (cone %.2f deg), height %.4g m, toe radius %.4g m%s\n"
               "%zu grains, %zu carpet spheres, %ld + %ld steps in %.1f s, %ld bonds broken\n",
               r.angle_deg, r.angle_se_deg, r.cone_angle_deg, r.height_m, r.toe_radius_m,
               r.touched_walls ? " (the heap reached the walls: widen it with a smaller heap.column_aspect_ratio)" : "",
               r.grains, r.carpet_spheres, r.settle_steps, r.release_steps, r.wall_seconds, r.broken_bonds);
  std::printf("heap: %s/heap.json\n", out_dir.c_str());
  return 0;
}


// demcal shear-box: the direct shear test of the spec's grains (experiments/shear_box.hpp). With
// --db the run is looked up in and stored into the run registry, keyed by the spec with its
// [shear_box] table, the seed and the physics id, as a triaxial run is.
int shear_box_command(const std::string& spec_path, uint64_t seed, const std::vector<std::string>& sets,
                      const std::string& out_dir, const std::string& db_path, bool plot, int threads_per_run) {
  std::vector<Override> spec_overrides, all;
  for (const std::string& s : sets) {
    all.push_back(parse_override(s));
    if (all.back().key.rfind("shear_box.", 0) != 0) spec_overrides.push_back(all.back());
  }
  const TriaxialSpec spec = load_spec(spec_path, spec_overrides);  // throws SpecError before anything runs
  refuse_relative_density(spec);
  const ShearBoxOptions options = load_shear_box_options(spec_path, all);
  std::string command = "demcal shear-box " + spec_path + " --seed " + std::to_string(seed);
  for (const std::string& s : sets) command += " --set " + s;
  command += " --out " + out_dir;
  if (!db_path.empty()) command += " --db " + db_path;
  std::error_code ec;
  const bool out_existed = fs::exists(out_dir);
  fs::create_directories(out_dir, ec);
  if (ec) throw SpecError(out_dir + ": cannot create the output folder: " + ec.message());
  const fs::path dir(out_dir);
  const std::string stored_spec = spec.canonical_toml + shear_box_canonical_toml(options);
  const std::string key = run_key(stored_spec, seed, kPhysicsId);
  std::unique_ptr<Registry> registry;
  if (!db_path.empty()) {
    registry = std::make_unique<Registry>(db_path);
    note_stale_runs(*registry);
    if (auto stored = registry->find_run(key); stored && stored->physics_id == kPhysicsId && fs::exists(registry->curve_path(key))) {
      const RunFile f = read_run_h5(registry->curve_path(key));
      const std::vector<ShearRow> curve = f.shear_box.empty() ? std::vector<ShearRow>{} : shear_rows(f.shear_box);
      std::fprintf(stderr, "cached: run %s is stored in %s, not simulated\n", key.c_str(), db_path.c_str());
      write_run_h5((dir / "run.h5").string(), f);
      write_shear_box_outputs(out_dir, curve, stored->summary_json, options, command, plot);
      std::fprintf(stderr, "status: %s\n", stored->outcome.text().c_str());
      std::printf("curve: %s\nsummary: %s\nrun: %s\n", (dir / "shear_curve.csv").c_str(), (dir / "summary.json").c_str(),
                  (dir / "run.h5").c_str());
      return stored->outcome.ok() ? 0 : kExitRunFailed;
    }
  }
  const int threads = engine_threads(threads_per_run, spec.particles);
  std::fprintf(stderr, "demcal %s (%s): direct shear, %ld grains, %.4g x %.4g m box at %.4g Pa, seed %llu, %d engine thread%s, spec %s\n",
               DEMCAL_VERSION, kPhysicsId, spec.particles, options.length_m, options.width_m, options.normal_stress_pa,
               static_cast<unsigned long long>(seed), threads, threads == 1 ? "" : "s", spec_path.c_str());
  const ProgressFn progress = throttled_progress([](const Progress& p) {
    if (std::string(p.phase) == "shearing")
      std::fprintf(stderr, "%-13s step %9ld  shear strain %6.3f %%  tau %9.1f Pa  %.3g steps/s  %4.0f s left", p.phase, p.step,
                   100.0 * p.axial_strain, p.q_pa, p.steps_per_s, p.seconds_left);
    else
      std::fprintf(stderr, "%-13s step %9ld  top plate %9.1f Pa  unbalanced %.3g  %.3g steps/s", p.phase, p.step, p.q_pa,
                   p.unbalanced, p.steps_per_s);
  });
  const ShearBoxResult r = run_shear_box(spec, options, seed, progress, threads);
  if (progress) std::fprintf(stderr, "\r\033[K");
  if (r.outcome.status == RunStatus::bad_input) {  // nothing written, and no empty folder left behind
    if (!out_existed) fs::remove(out_dir, ec);
    throw SpecError(r.outcome.reason);
  }
  for (const std::string& w : r.warnings) std::fprintf(stderr, "warning: %s\n", w.c_str());
  const std::string summary = shear_summary_json(r, options, seed, command);
  write_run_h5((dir / "run.h5").string(), RunFile{stored_spec, seed, r.outcome, summary, kPhysicsId, {}, RunScalars{}, {},
                                                  r.ok() ? shear_columns(r.curve) : ShearColumns{}});
  write_shear_box_outputs(out_dir, r.curve, summary, options, command, plot);
  if (registry) store_shear_box_run(*registry, spec, options, seed, kPhysicsId, r, command);
  if (!r.ok()) {
    std::fprintf(stderr, "status: %s\nsummary: %s\n", r.outcome.text().c_str(), (dir / "summary.json").c_str());
    return kExitRunFailed;
  }
  const ShearBoxMetrics m = shear_box_metrics(r.curve, options.normal_stress_pa);
  std::fprintf(stderr,
               "height %.4g m, e0 %.4f; tau_peak %.4g Pa at shear strain %.4f (phi %.2f deg), residual %.4g Pa (phi %.2f deg), "
               "max dilation %.3g m, dilation angle %.2f deg; sigma_n within %.2f %%\n%ld steps (%ld consolidation, %ld shearing) in %.1f s\n",
               r.height_m, r.e0, m.tau_peak_pa, m.shear_strain_at_peak, m.phi_peak_deg, m.tau_residual_pa, m.phi_residual_deg,
               m.max_dilation_m, m.dilation_angle_deg, 100.0 * m.normal_stress_max_deviation,
               r.consolidation_steps + r.shear_steps, r.consolidation_steps, r.shear_steps, r.wall_seconds);
  std::printf("curve: %s\nsummary: %s\nrun: %s\n", (dir / "shear_curve.csv").c_str(), (dir / "summary.json").c_str(),
              (dir / "run.h5").c_str());
  if (plot) std::printf("plot: %s\n", (dir / "shear.svg").c_str());
  return 0;
}
}  // namespace

int main(int argc, char** argv) {
  // Under mpirun, ranks 1..K-1 only simulate what rank 0 hands them; they read no flags and open no file.
  MpiSession mpi(argc, argv);
  if (mpi.is_worker()) return serve_as_mpi_worker();
  CLI::App app{"demcal: calibration and uncertainty workbench for DEM models of railway ballast"};
  app.set_version_flag("--version", std::string(DEMCAL_VERSION) + " (" + kPhysicsId + ")");
  app.require_subcommand(1);

  std::string spec_path = DEMCAL_DEFAULT_SPEC;
  uint64_t seed = 1;
  std::vector<std::string> sets;
  std::string out_dir = "out/run";
  CLI::App* run = app.add_subcommand("run", "run one triaxial test: curve.csv, summary.json, run.h5 in --out");
  run->add_option("spec", spec_path, "spec file (TOML); default: the Jimenez clean-ballast spec")->capture_default_str();
  run->add_option("--seed", seed, "random seed of the sample")->capture_default_str();
  run->add_option("--set", sets, "override a spec value, section.key=value (repeatable)");
  run->add_option("--out", out_dir, "output folder")->capture_default_str();
  std::string run_db;
  run->add_option("--db", run_db, "run database: reuse the run if stored, store it if not (default: none, always simulate)");
  int run_threads = 0;
  run->add_option("--threads-per-run", run_threads,
                  "engine threads (default 0: all cores from " + std::to_string(kThreadedRunParticles) +
                      " particles, else 1; results do not depend on it)")
      ->check(CLI::NonNegativeNumber);
  double run_fabric = 0;
  run->add_option("--fabric", run_fabric,
                  "contact-network snapshots every this much axial strain while shearing (e.g. 0.01): fabric.csv, "
                  "fabric_rose.csv, force_distribution.csv, /fabric in run.h5, plots; always simulates")
      ->check(CLI::PositiveNumber);
  bool run_no_plot = false;
  run->add_flag("--no-plot", run_no_plot, "with --fabric: skip the plots (no gnuplot needed)");

  std::string heap_spec = DEMCAL_DEFAULT_HEAP_SPEC, heap_out = "out/heap";
  uint64_t heap_seed = 1;
  std::vector<std::string> heap_sets;
  bool heap_no_plot = false;
  CLI::App* heap = app.add_subcommand("heap", "heap test: the angle of repose of a spec's grains (heap.json, profile.csv, heap.svg)");
  heap->add_option("spec", heap_spec, "spec file (TOML) with the grains, material and an optional [heap] table")->capture_default_str();
  heap->add_option("--seed", heap_seed, "random seed")->capture_default_str();
  heap->add_option("--set", heap_sets, "override a spec or heap value, section.key=value (repeatable)");
  heap->add_option("--out", heap_out, "output folder")->capture_default_str();
  heap->add_flag("--no-plot", heap_no_plot, "skip heap.svg (no gnuplot needed)");
  int heap_threads = 0;
  heap->add_option("--threads-per-run", heap_threads, "engine threads (default 0: as for run)")->check(CLI::NonNegativeNumber);


  std::string sb_spec = DEMCAL_DEFAULT_SHEAR_BOX_SPEC, sb_out = "out/shear-box", sb_db;
  uint64_t sb_seed = 1;
  std::vector<std::string> sb_sets;
  bool sb_no_plot = false;
  int sb_threads = 0;
  CLI::App* shear_box = app.add_subcommand(
      "shear-box", "direct shear test of a spec's grains: a split box under a normal stress (shear_curve.csv, summary.json, run.h5, shear.svg)");
  shear_box->add_option("spec", sb_spec, "spec file (TOML) with the grains, material and an optional [shear_box] table")->capture_default_str();
  shear_box->add_option("--seed", sb_seed, "random seed")->capture_default_str();
  shear_box->add_option("--set", sb_sets, "override a spec or shear_box value, section.key=value (repeatable)");
  shear_box->add_option("--out", sb_out, "output folder")->capture_default_str();
  shear_box->add_option("--db", sb_db, "run registry (SQLite): reuse the stored run or store this one");
  shear_box->add_flag("--no-plot", sb_no_plot, "skip shear.svg (no gnuplot needed)");
  shear_box->add_option("--threads-per-run", sb_threads, "engine threads (default 0: as for run)")->check(CLI::NonNegativeNumber);

  app.add_subcommand("keys", "list every key a spec may hold, every section, with its type, default and range")->callback([] {
    std::cout << describe_spec_keys() << describe_study_keys() << describe_heap_keys() << describe_shear_box_keys()
              << describe_calibration_keys()
              << "# contact laws\n" << describe_contact_laws();
  });
  app.add_subcommand("fields", "list the run scalars and curve columns every run reports, with units and meanings")->callback([] {
    std::cout << describe_run_outputs() << "# shear-box curve columns: shear_curve.csv, run.h5 /shear_box (experiments/shear_box.hpp)\n";
    for (const char* c : kShearColumns) std::cout << c << "\n";
  });

  StudyOptions rep, cov;
  auto study_flags = [](CLI::App* c, StudyOptions& o, const char* default_out) {
    o.out_dir = default_out;
    c->add_option("spec", o.spec_path, "spec file (TOML)")->capture_default_str();
    c->add_option("--seeds", o.seeds, "replicas (seeds first-seed, first-seed+1, ...)");
    c->add_option("--first-seed", o.first_seed, "seed of the first replica")->capture_default_str();
    c->add_option("--threads", o.threads, "runs at once (default: the cores over --threads-per-run; results do not depend on it)");
    c->add_option("--threads-per-run", o.threads_per_run, "engine threads of each run (results do not depend on it)")
        ->capture_default_str()->check(CLI::PositiveNumber);
    c->add_option("--set", o.sets, "override a spec value, section.key=value (repeatable)");
    c->add_option("--db", o.db_path, "run database (default: demcal.sqlite in the output folder's parent)");
    c->add_option("--out", o.out_dir, "output folder")->capture_default_str();
    c->add_flag("--quiet", o.quiet, "no per-run log lines");
    c->add_option("--plan", o.plan_dir, "batch mode: write the runs not yet stored as tasks in this folder, simulate nothing "
                                        "(then demcal worker, demcal ingest)");
  };
  CLI::App* replicate = app.add_subcommand("replicate", "one spec over seeds: runs.csv, stats.csv, report.md");
  study_flags(replicate, rep, "out/replicate");
  CLI::App* cov_study = app.add_subcommand("cov-study", "spec over particle counts and seeds: cov.csv, critical.json, report.md");
  study_flags(cov_study, cov, "out/cov-study");
  cov_study->add_option("--sizes", cov.sizes, "particle counts, e.g. 500,1000,2000")->delimiter(',');
  cov_study->add_option("--threshold", cov.threshold, "cov_ci threshold for the critical N (default 0.05)");
  cov_study->add_option("--quantities", cov.quantities, "quantities for the critical N (default E0_pa,q_ult_pa)")->delimiter(',');
  SweepOptions swp;
  CLI::App* sweep = app.add_subcommand("sweep", "a spec key (or a grid of two) over values, replicated over seeds: points.csv, runs.csv, report.md");
  study_flags(sweep, swp.study, "out/sweep");
  sweep->add_option("--key", swp.key, "the spec key to sweep, e.g. fouling.vci")->required();
  sweep->add_option("--values", swp.values, "its values, e.g. 0,0.1,0.2 (ratios are to the first)")->delimiter(',')->required();
  sweep->add_option("--with", swp.with, "KEY=v1,v2,...: a key whose values go one by one with --values (repeatable)");
  sweep->add_option("--key2", swp.key2, "a second key: the sweep is the grid of both");
  sweep->add_option("--values2", swp.values2, "the second key's values")->delimiter(',');
  sweep->add_flag("--unpaired", swp.unpaired, "each point its own seeds (default: the same seeds at every point, paired ratios)");
  CalibrateOptions cal;
  CLI::App* calibrate_cmd = app.add_subcommand("calibrate", "tune spec parameters to lab curves: best.json, evaluations.csv");
  calibrate_cmd->add_option("spec", cal.spec_path, "spec file (TOML)")->capture_default_str();
  calibrate_cmd->add_option("--param", cal.params, "name:lower:upper[:log] (repeatable; default: [calibration] parameters)");
  calibrate_cmd->add_option("--target", cal.targets, "lab curve FILE@CONFINING_PA[@e0=E or @relative_density=DR] (repeatable; default: [calibration] targets); a state brings that target's runs to it by their compaction friction, found before any run");
  calibrate_cmd->add_option("--seeds", cal.seeds, "replicas per evaluation, the same seeds every time (default: [calibration] seeds, else 3)");
  calibrate_cmd->add_option("--target-replicas", cal.target_replicas, "how many specimens or runs each target curve is the mean curve of: it sets the target's noise and, with --method bayes, what such a mean does to its peak (default: [calibration] target_replicas, else 1)");
  calibrate_cmd->add_option("--first-seed", cal.first_seed, "seed of the first replica")->capture_default_str();
  calibrate_cmd->add_option("--budget", cal.budget, "simulations at most (default: [calibration] budget, else 60)");
  calibrate_cmd->add_option("--threads", cal.threads, "runs at once (default: the cores over --threads-per-run)");
  calibrate_cmd->add_option("--threads-per-run", cal.threads_per_run, "engine threads of each run (results do not depend on it)")
      ->capture_default_str()->check(CLI::PositiveNumber);
  calibrate_cmd->add_option("--set", cal.sets, "override a spec value, section.key=value (repeatable)");
  calibrate_cmd->add_option("--db", cal.db_path, "run database (default: demcal.sqlite in the output folder's parent)");
  calibrate_cmd->add_option("--out", cal.out_dir, "output folder")->capture_default_str();
  calibrate_cmd->add_option("--method", cal.method, "bayes (emulator + MCMC: posterior_summary.csv, design.csv, sobol.csv, report.md) or least-squares (maximin design + Ceres, linearised intervals: best.json, evaluations.csv); default: [calibration] method, else bayes");
  calibrate_cmd->add_option("--replicates", cal.replicates, "bayes: runs at the box centre that measure the packing noise (default: [calibration] replicates, else 20)");
  calibrate_cmd->add_option("--initial-runs", cal.bayes.initial_runs, "bayes: maximin design size (default 10 per parameter, and per condition with --emulate-conditions)");
  calibrate_cmd->add_flag("--emulate-conditions", cal.bayes.emulate_conditions,
                          "bayes: the emulators take each test's confining stress and void ratio (or relative density) as inputs "
                          "beside the parameters, and every DEM run simulates one target: one calibration over a material's tests "
                          "at the cost of one simulation per run");
  calibrate_cmd->add_option("--rounds", cal.bayes.rounds, "bayes: adaptive rounds at most (default 3; with --emulate-conditions 6)")->check(CLI::NonNegativeNumber);
  calibrate_cmd->add_option("--batch", cal.bayes.batch_runs, "bayes: runs per adaptive round (default 5; with --emulate-conditions 2 per target)")->check(CLI::NonNegativeNumber);
  calibrate_cmd->add_option("--predictive-runs", cal.bayes.predictive_runs, "bayes: DEM runs at posterior draws for the predictive band")->capture_default_str();
  DensityOptions dens;
  CLI::App* density_cmd = app.add_subcommand("calibrate-density", "find the compaction friction that gives a void ratio: density.json");
  density_cmd->add_option("spec", dens.spec_path, "spec file (TOML)")->capture_default_str();
  density_cmd->add_option("--void-ratio", dens.void_ratio, "target void ratio after isotropic compression");
  density_cmd->add_option("--relative-density", dens.relative_density, "target Dr = (e_max - e)/(e_max - e_min), a fraction");
  density_cmd->add_option("--seeds", dens.seeds, "replicas per void ratio")->capture_default_str();
  density_cmd->add_option("--first-seed", dens.first_seed, "seed of the first replica")->capture_default_str();
  density_cmd->add_option("--threads", dens.threads, "worker threads (default: all cores)");
  density_cmd->add_option("--set", dens.sets, "override a spec value, section.key=value (repeatable)");
  density_cmd->add_option("--db", dens.db_path, "run database (default: demcal.sqlite in the output folder's parent)");
  density_cmd->add_option("--out", dens.out_dir, "output folder")->capture_default_str();
  PredictOptions pred;
  CLI::App* predict_cmd = app.add_subcommand("predict", "DEM runs at posterior draws on new targets (another density, other stresses): predictive.csv, prediction.json, report.md");
  predict_cmd->add_option("spec", pred.spec_path, "spec file (TOML); triaxial.relative_density in it or in --set brings each run to that density")->required();
  predict_cmd->add_option("--posterior", pred.posterior, "a Bayesian calibration's folder or its posterior_samples.csv")->required();
  predict_cmd->add_option("--target", pred.targets, "lab curve FILE@CONFINING_PA[@e0=E or @relative_density=DR] (repeatable; default: [calibration] targets); a state brings that target's runs to it");
  predict_cmd->add_option("--runs", pred.runs, "DEM runs, each at a posterior draw with its own seeds; 0: a calibration over conditions' emulators alone")->capture_default_str();
  predict_cmd->add_option("--first-seed", pred.first_seed, "seed base, as calibrate's")->capture_default_str();
  predict_cmd->add_option("--set", pred.sets, "override a spec value, section.key=value (repeatable)");
  predict_cmd->add_option("--threads", pred.threads, "runs at once (default: the cores over --threads-per-run)");
  predict_cmd->add_option("--threads-per-run", pred.threads_per_run, "engine threads of each run (results do not depend on it)")->check(CLI::PositiveNumber);
  predict_cmd->add_option("--db", pred.db_path, "run database (default: demcal.sqlite in the output folder's parent)");
  predict_cmd->add_option("--out", pred.out_dir, "output folder")->capture_default_str();
  std::vector<std::string> compare_variants;
  std::string compare_out = "out/compare";
  CLI::App* compare_cmd = app.add_subcommand(
      "compare-models", "rank model variants (each calibrated, then predicted on the same held-out tests) by their held-out interval "
                        "scores: report.md, comparison.csv, held_out.csv");
  compare_cmd->add_option("--variant", compare_variants, "NAME=CALIBRATION_DIR,PREDICTION_DIR: a `calibrate --method bayes` folder and the "
                                                         "`predict` folder of its posterior on the held-out tests (two or more)")->required();
  compare_cmd->add_option("--out", compare_out, "output folder")->capture_default_str();
  std::string shape_name;
  int shape_orientations = 200;
  CLI::App* shape = app.add_subcommand("shape", "a clump template's volume, centroid, inertia and 2-D shape indices (JSON)");
  shape->add_option("template", shape_name, "a CSV of x_m, y_m, z_m, radius_m, or a template in experiments/shapes/")->required();
  shape->add_option("--orientations", shape_orientations, "random orientations for the 2-D indices")->capture_default_str();
  GrainRequest grain;
  CLI::App* make_grain = app.add_subcommand("make-grain", "an angular multi-sphere grain: a ballast-like polyhedron filled with spheres, as a clump template CSV");
  make_grain->add_option("out", grain.out, "the template CSV to write")->required();
  make_grain->add_option("--length-m", grain.length_m, "long dimension L, m")->capture_default_str();
  make_grain->add_option("--elongation", grain.elongation, "I/L of the polyhedron")->capture_default_str();
  make_grain->add_option("--flatness", grain.flatness, "S/I of the polyhedron")->capture_default_str();
  make_grain->add_option("--faces", grain.faces, "random faces besides the six axis ones")->capture_default_str();
  make_grain->add_option("--spheres", grain.spheres, "spheres in the clump (Ngo: 25 to 40)")->capture_default_str();
  make_grain->add_option("--min-radius-fraction", grain.min_radius_fraction, "smallest sphere over the largest inscribed one")->capture_default_str();
  make_grain->add_option("--seed", grain.seed, "seed of the faces")->capture_default_str();
  std::string db_file;
  CLI::App* db = app.add_subcommand("db", "what a run database holds: runs per physics id (stale ones marked), integrity check");
  db->add_option("file", db_file, "the run database (e.g. out/demcal.sqlite)")->required();
  std::string batch_dir, ingest_db;
  int shard_index = 0, shards = 1;
  CLI::App* worker = app.add_subcommand("worker", "batch mode: run one shard of a plan (tasks index, index + shards, ...); opens no database");
  worker->add_option("plan", batch_dir, "the plan folder (a study command's --plan)")->required();
  worker->add_option("--index", shard_index, "this shard, 0 <= index < shards (e.g. $SLURM_ARRAY_TASK_ID)")->required();
  worker->add_option("--shards", shards, "how many shards the plan is cut into")->capture_default_str();
  CLI::App* ingest = app.add_subcommand("ingest", "batch mode: store a plan's results in the run database (its single writer)");
  ingest->add_option("plan", batch_dir, "the plan folder")->required();
  ingest->add_option("--db", ingest_db, "run database (default: demcal.sqlite in the plan folder's parent)");
  std::string report_dir;
  CLI::App* report = app.add_subcommand("report", "rebuild report.md, tables and plots of a finished study");
  report->add_option("dir", report_dir, "the study's output folder")->required();

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? 0 : kExitBadInput;
  }
  try {
    if (*run) return run_command(spec_path, seed, sets, out_dir, run_db, run_threads, run_fabric, run_no_plot);
    if (*replicate) return study_command("replicate", rep, command_line(argc, argv));
    if (*cov_study) return study_command("cov-study", cov, command_line(argc, argv));
    if (*sweep) return sweep_command(swp, command_line(argc, argv));
    if (*report) return report_command(report_dir);
    if (*worker) {
      const ShardSummary s = run_plan_shard(batch_dir, shard_index, shards);
      std::fprintf(stderr, "shard %d of %d: %zu runs simulated, %zu already had results\n", shard_index, shards, s.ran, s.already_done);
      return 0;
    }
    if (*ingest) {
      if (!fs::exists(fs::path(batch_dir) / "plan.tsv")) throw SpecError(batch_dir + ": no plan.tsv (not a plan folder)");
      Registry registry(ingest_db.empty() ? default_db(batch_dir) : ingest_db);
      const IngestSummary s = ingest_plan(batch_dir, registry, kPhysicsId);
      const std::string missing = s.missing ? " (tasks " + s.missing_indices + ": run their shards again)" : "";
      const std::string errors = s.errors ? "; the first: " + s.first_error : "";
      std::fprintf(stderr, "ingest: %zu runs stored, %zu were already stored, %zu without a result yet%s, %zu errors%s\n",
                   s.stored, s.already_stored, s.missing, missing.c_str(), s.errors, errors.c_str());
      return s.missing || s.errors ? kExitRunFailed : 0;
    }
    if (*db) return db_command(db_file);
    if (*calibrate_cmd) return calibrate_command(cal, command_line(argc, argv));
    if (*density_cmd) return density_command(dens);
    if (*predict_cmd) return predict_command(pred, command_line(argc, argv));
    if (*compare_cmd) return compare_models_command(compare_variants, compare_out, command_line(argc, argv));
    if (*shape) return shape_command(shape_name, shape_orientations);
    if (*make_grain) return make_grain_command(grain);
    if (*heap) return heap_command(heap_spec, heap_seed, heap_sets, heap_out, !heap_no_plot, heap_threads);
    if (*shear_box) return shear_box_command(sb_spec, sb_seed, sb_sets, sb_out, sb_db, !sb_no_plot, sb_threads);
  } catch (const SpecError& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return kExitBadInput;
  } catch (const RunFailure& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return kExitRunFailed;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 1;
  }
  return 0;
}
