// demcal run, heap, shear-box, report and db: one test of a spec, and what a study folder or a run
// database holds.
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
#include "fabric_report.hpp"
#include "grain_generator.hpp"
#include "registry.hpp"
#include "replication.hpp"
#include "report.hpp"
#include "run_h5.hpp"
#include "run_outputs.hpp"
#include "simulator.hpp"
#include "spec.hpp"
#include "study.hpp"
#include "sweep.hpp"
#include "sweep_report.hpp"
#include "triaxial.hpp"

namespace fs = std::filesystem;

namespace demcal::cli {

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

namespace {

// With --db the run is looked up in (and stored into) the run registry; without it a single run
// always simulates, so that benchmarks and quick checks never read a cached result.

}  // namespace

// fabric_step > 0 (`--fabric`): snapshots of the contact network every fabric_step of axial strain
// (experiments/fabric_recorder.hpp); the run then always simulates, since stored runs keep no contacts.
int run_command(const std::string& spec_path, uint64_t seed, const std::vector<std::string>& sets, const std::string& out_dir,
                const std::string& db_path, int threads_per_run, double fabric_step, bool no_plot, bool quiet) {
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
  if (spec.simulator.enabled()) std::fprintf(stderr, "simulator: %s (in %s)\n", spec.simulator.command.c_str(), spec.simulator.folder.c_str());
  const fs::path dir(out_dir);
  std::unique_ptr<Registry> registry;
  const std::string key = run_key_for(spec, nullptr, seed, kPhysicsId);
  if (!db_path.empty()) {
    registry = std::make_unique<Registry>(db_path);
    note_stale_runs(*registry);
    if (auto stored = fabric_step == 0 ? find_usable_run(*registry, key, kPhysicsId) : std::nullopt) {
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
  ProgressFn progress = quiet ? ProgressFn{} : terminal_progress();
  FabricRecorder fabric(fabric_step, FabricOptions{.fine_radius_below_m = fine_radius_threshold_m(spec)});
  if (fabric_step > 0 && spec.simulator.enabled())
    throw SpecError(spec_path + ": --fabric records demcal's own contact network; the spec's [simulator] runs another engine");
  TriaxialResult result = simulate_triaxial(spec, seed, key, progress, threads, fabric_step > 0 ? fabric.observer() : ShearObserver{});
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
  if (registry) store_finished_run(*registry, spec, seed, kPhysicsId, result, metrics);

  if (!result.ok()) {
    std::fprintf(stderr, "status: %s\nsummary: %s\n", result.outcome.text().c_str(), (dir / "summary.json").c_str());
    return kExitRunFailed;
  }
  std::fprintf(stderr, "e0 %.4f  q_peak %.1f Pa at eps_a %.4f  phi_peak %.2f deg  E0 %.4g Pa  q_ult %.4g Pa  E50 %.4g Pa\n",
               result.e0, metrics.q_peak_pa, metrics.axial_strain_at_peak, metrics.phi_peak_deg, metrics.fit.E0_pa,
               metrics.fit.q_ult_pa, metrics.E50_pa);
  if (spec.simulator.enabled()) std::fprintf(stderr, "simulated by the external engine in %.1f s\n", result.wall_seconds);
  else std::fprintf(stderr, "%ld steps (%ld compression, %ld shearing) in %.1f s, %.3g particle-steps/s\n",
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
    std::fprintf(stderr, "%-9s step %9ld  kinetic energy / rest %.3g  %.3g steps/s", p.phase, p.step, p.kinetic_energy_ratio, p.steps_per_s);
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
  const std::string key = run_key_for(spec, &options, seed, kPhysicsId);
  std::unique_ptr<Registry> registry;
  if (!db_path.empty()) {
    registry = std::make_unique<Registry>(db_path);
    note_stale_runs(*registry);
    if (auto stored = find_usable_run(*registry, key, kPhysicsId)) {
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
                   100.0 * p.shear_strain, p.shear_stress_pa, p.steps_per_s, p.seconds_left);
    else
      std::fprintf(stderr, "%-13s step %9ld  top plate %9.1f Pa  unbalanced %.3g  %.3g steps/s", p.phase, p.step, p.normal_stress_pa,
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
  write_run_h5((dir / "run.h5").string(), RunFile{stored_spec_toml(spec, &options), seed, r.outcome, summary, kPhysicsId, {}, RunScalars{}, {},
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

}  // namespace demcal::cli
