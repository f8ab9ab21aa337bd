// demcal calibrate, calibrate-density, predict and compare-models: fitting a spec to lab curves,
// and what the fitted model predicts.
#include "commands.hpp"

#include <CLI/CLI.hpp>
#include <fmt/format.h>
#include <nlohmann/json.hpp>
#include <unistd.h>

#include <algorithm>
#include <charconv>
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

namespace demcal::cli {

namespace {
// --batch N: a whole number of runs, at least 1 (`workers` is read before this).
int parse_batch(const std::string& text) {
  int n = 0;
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), n);
  if (ec != std::errc() || end != text.data() + text.size() || n < 1)
    throw SpecError("--batch " + text + ": expected a whole number of runs per round (1 or more) or `workers`");
  return n;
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

}  // namespace

int calibrate_command(const CalibrateOptions& o, const std::string& command) {
  CalibrationProblem problem;
  problem.spec_path = o.spec_path;
  for (const std::string& s : o.sets) problem.overrides.push_back(parse_override(s));
  if (o.seeds < 0 || o.budget < 0) throw SpecError("--seeds and --budget: expected positive integers");
  const CalibrationMethod flag = o.method.empty() ? CalibrationMethod::not_given : parse_calibration_method(o.method, "--method " + o.method);
  // Flags win over the spec's [calibration] table, item by item.
  const CalibrationTable table = load_calibration_table(o.spec_path);
  const CalibrationMethod method = flag != CalibrationMethod::not_given ? flag : table.method;
  const bool bayes = method == CalibrationMethod::bayes;
  if (bayes && o.seeds > 0) throw SpecError("--seeds: for --method least-squares; the Bayesian method measures the noise with --replicates");
  if (!bayes && o.bayes.pool != 1) throw SpecError("--pool: pools Bayesian calibrations (--method bayes); least squares has no posterior to pool");
  if (!bayes && o.replicates > 0) throw SpecError("--replicates: for --method bayes; least squares uses --seeds");
  if (o.replicates < 0) throw SpecError("--replicates: expected a positive integer");
  for (const std::string& p : o.params) problem.parameters.push_back(parse_parameter(p));
  if (o.params.empty()) problem.parameters = table.parameters;
  for (const std::string& t : o.targets) problem.targets.push_back(read_lab_target(t));
  if (o.targets.empty()) problem.targets = table.targets;
  const int seeds = o.seeds > 0 ? o.seeds : table.seeds;
  const long budget = o.budget > 0 ? o.budget : table.budget;
  problem.seeds = replica_seeds(o.first_seed, seeds);
  if (o.target_replicas != 0 && !(o.target_replicas >= 1)) throw SpecError("--target-replicas: expected a number >= 1");
  problem.target_replicas = o.target_replicas > 0 ? o.target_replicas : table.target_replicas;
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
    if (o.batch == "workers") b.workers = mpi_workers() > 0 ? mpi_workers() : runs_at_once(b.parallelism);
    else if (!o.batch.empty()) b.batch_runs = parse_batch(o.batch);
    b.replicates = o.replicates > 0 ? o.replicates : table.replicates;
    // A budget (flag or [calibration]) caps the runs; each run simulates every target once.
    const long given = o.budget > 0 ? o.budget : table.budget_given ? table.budget : 0;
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
  if (bayes) return b.pool > 1 ? calibrate_bayes_pooled(problem, registry, b) : calibrate_bayes(problem, registry, b);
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
  for (const Identification& id : unc.identification) rep.verdicts.push_back({id.name(), id.reasons(), id.notes_text()});
  if (unc.ok) rep.jacobian_steps = unc.jacobian_steps, rep.jacobian_noise_shares = unc.jacobian_noise_shares;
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

namespace {

// demcal predict: DEM runs at draws of a calibration's posterior on targets it did not see, and the
// predictive band's coverage of each measured curve (calibrate/prediction.hpp).

constexpr long kPredictSeedIndex = 1000000;  // as the calibration's own predictive runs

}  // namespace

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

namespace {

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

}  // namespace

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

}  // namespace demcal::cli
