// demcal command line: the flags of every command, parsed into its options (commands.hpp) and
// handed to it. Exit status: 0 done, 2 bad input (spec, flags, files), 3 the run failed
// numerically (its summary.json says why), 1 anything else.
#include <CLI/CLI.hpp>

#include <cstdio>
#include <filesystem>
#include <iostream>

#include "batch.hpp"
#include "commands.hpp"
#include "heap.hpp"
#include "mpi_dispatch.hpp"
#include "pair_kernels.hpp"
#include "physics_id.hpp"
#include "problem.hpp"
#include "run_outputs.hpp"
#include "shear_box.hpp"
#include "study.hpp"
#include "study_table.hpp"

namespace fs = std::filesystem;
using namespace demcal;
using namespace demcal::cli;

int main(int argc, char** argv) {
  // DEMCAL_PAIR_KERNEL=scalar|avx2|avx512 runs any command on a narrower pair kernel than the CPU's
  // widest (the results' bits are the same; engine/pair_kernels.hpp). Read by every rank.
  try {
    set_pair_kernel_from_environment();
  } catch (const std::invalid_argument& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 2;
  }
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
  bool run_quiet = false;
  run->add_flag("--quiet", run_quiet, "no progress line (there is none when stderr is not a terminal)");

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
    std::cout << describe_run_outputs();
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
  cov_study->add_option("--threshold", cov.threshold, "cov_ci threshold for the critical N (default: [study] threshold, else " + study_key_default("threshold") + ")");
  cov_study->add_option("--quantities", cov.quantities, "quantities for the critical N (default: [study] quantities, else " + study_key_default("quantities") + ")")->delimiter(',');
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
  calibrate_cmd->add_option("--seeds", cal.seeds, "replicas per evaluation, the same seeds every time (default: [calibration] seeds, else " + calibration_key_default("seeds") + ")");
  calibrate_cmd->add_option("--target-replicas", cal.target_replicas, "how many specimens or runs each target curve is the mean curve of: it sets the target's noise and, with --method bayes, what such a mean does to its peak (default: [calibration] target_replicas, else " + calibration_key_default("target_replicas") + ")");
  calibrate_cmd->add_option("--first-seed", cal.first_seed, "seed of the first replica")->capture_default_str();
  calibrate_cmd->add_option("--budget", cal.budget, "simulations at most (default: [calibration] budget, else " + calibration_key_default("budget") + " with least squares and no cap with bayes; least squares' uncertainty may add 2 evaluations a parameter where its Jacobian is noisy)");
  calibrate_cmd->add_option("--threads", cal.threads, "runs at once (default: the cores over --threads-per-run)");
  calibrate_cmd->add_option("--threads-per-run", cal.threads_per_run, "engine threads of each run (results do not depend on it)")
      ->capture_default_str()->check(CLI::PositiveNumber);
  calibrate_cmd->add_option("--set", cal.sets, "override a spec value, section.key=value (repeatable)");
  calibrate_cmd->add_option("--db", cal.db_path, "run database (default: demcal.sqlite in the output folder's parent)");
  calibrate_cmd->add_option("--out", cal.out_dir, "output folder")->capture_default_str();
  calibrate_cmd->add_option("--method", cal.method, "bayes (emulator + MCMC: posterior_summary.csv, design.csv, sobol.csv, report.md) or least-squares (maximin design + Ceres, linearised intervals: best.json, evaluations.csv); default: [calibration] method, else " + calibration_key_default("method"));
  calibrate_cmd->add_option("--replicates", cal.replicates, "bayes: runs at the box centre that measure the packing noise (default: [calibration] replicates, else " + calibration_key_default("replicates") + ")");
  calibrate_cmd->add_option("--posterior-replicates", cal.bayes.posterior_replicates, "bayes: runs at the first posterior's median (after the initial design) that measure the packing noise again where the likelihood reads it; the centre's replicates then only place that first posterior (0: the noise is the centre's)")->capture_default_str()->check(CLI::NonNegativeNumber);
  calibrate_cmd->add_option("--initial-runs", cal.bayes.initial_runs, "bayes: maximin design size (default 10 per parameter, and per condition with --emulate-conditions)");
  calibrate_cmd->add_flag("--emulate-conditions", cal.bayes.emulate_conditions,
                          "bayes: the emulators take each test's confining stress and void ratio (or relative density) as inputs "
                          "beside the parameters, and every DEM run simulates one target: one calibration over a material's tests "
                          "at the cost of one simulation per run");
  calibrate_cmd->add_option("--rounds", cal.bayes.rounds, "bayes: adaptive rounds at most (default 3; with --emulate-conditions 6)")->check(CLI::NonNegativeNumber);
  calibrate_cmd->add_option("--batch", cal.batch, "bayes: runs per adaptive round, a count (default 5; with --emulate-conditions 2 per target) or `workers`: as many as the threads or MPI workers make at once, and at least the default, so that none waits (the design then depends on the worker count)");
  calibrate_cmd->add_option("--predictive-runs", cal.bayes.predictive_runs, "bayes: DEM runs at posterior draws for the predictive band")->capture_default_str();
  calibrate_cmd->add_option("--pool", cal.bayes.pool, "bayes: K independent calibrations (first seeds --first-seed + 1000 k, each its own replicates, design and emulators, in OUT/calibration_k), their posteriors pooled as an equal mixture in OUT, so that the interval carries the calibration's own draw")->capture_default_str();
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
    if (*run) return run_command(spec_path, seed, sets, out_dir, run_db, run_threads, run_fabric, run_no_plot, run_quiet);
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
