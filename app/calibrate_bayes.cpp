#include "calibrate_bayes.hpp"

#include <fmt/format.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>

#include "bayes.hpp"
#include "bayes_dem.hpp"
#include "bayes_outputs.hpp"
#include "openturns_setup.hpp"
#include "bayes_report.hpp"
#include "condition_emulator.hpp"
#include "physics_id.hpp"
#include "summaries.hpp"
#include "run_outputs.hpp"

namespace fs = std::filesystem;

namespace demcal {

constexpr int kEmulatorDraws = 1000;  // posterior draws kept with the emulators

namespace {
constexpr long kPredictiveSeedIndex = 1000000;  // predictive runs' seeds, far from the design's
constexpr size_t kSobolBaseSize = 4000;
}  // namespace

BayesOptions bayes_options(const CalibrationProblem& problem, const BayesCommandOptions& c) {
  BayesOptions o;
  if (c.emulate_conditions) o.use_condition_defaults(problem.targets.size());
  o.replicates = c.replicates;
  o.posterior_replicates = c.posterior_replicates;
  o.initial_runs = c.initial_runs;
  if (c.rounds >= 0) o.max_rounds = c.rounds;
  if (c.batch_runs >= 0) o.batch_runs = c.batch_runs;
  else o.batch_runs = std::max(o.batch_runs, c.workers);
  o.max_runs = c.max_runs;
  o.target_replicas = problem.target_replicas;
  o.seed = c.first_seed;
  if (c.predictive_runs < 0) throw SpecError("--predictive-runs: expected 0 or more");
  if (c.pool < 1 || c.pool > kMaxPool) throw SpecError(fmt::format("--pool {}: expected 1 to {} calibrations", c.pool, kMaxPool));
  if (c.pool > 1 && c.emulate_conditions)
    throw SpecError("--pool with --emulate-conditions: a pooled folder keeps no emulators for `demcal predict` to read; "
                    "calibrate over the conditions without --pool");
  const BayesProblem bp = bayes_problem(problem, c.emulate_conditions);  // checks the lab curves
  size_t per_block = 0;
  for (int b : bp.summary_block)
    per_block = std::max<size_t>(per_block, std::count(bp.summary_block.begin(), bp.summary_block.end(), b));
  if (c.pool > 1) {
    // Every run of a calibration has a seed first_seed + index * targets + target; the design and
    // adaptive indices must stay below the stride, or calibration k + 1 would reuse its runs.
    const long most_requests = o.max_runs > 0 ? o.max_runs
                                              : o.replicates + o.posterior_replicates + o.initial_design_runs(problem.parameters.size()) +
                                                    static_cast<long>(o.max_rounds) * o.batch_runs;
    const uint64_t seeds = static_cast<uint64_t>(most_requests) * problem.targets.size();
    if (seeds >= kPoolSeedStride)
      throw SpecError(fmt::format("--pool {}: each calibration may use up to {} seeds ({} runs x {} targets), more than the {} between "
                                  "the calibrations' first seeds; lower --rounds or --batch, or set --budget",
                                  c.pool, seeds, most_requests, problem.targets.size(), kPoolSeedStride));
  }
  std::string error;
  if (!o.IsValid(problem.parameters.size(), per_block, &error, bp.block_conditions.size(),
                 bp.has_conditions() ? bp.block_conditions.front().size() : 0))
    throw SpecError("calibrate --method bayes: " + error);
  return o;
}

int calibrate_bayes(const CalibrationProblem& problem, Registry& registry, const BayesCommandOptions& c,
                    std::vector<Verdict>* verdicts) {
  BayesOptions o = bayes_options(problem, c);
  DemSimulator sim(problem, c.first_seed, registry, c.parallelism, kPhysicsId);
  const BayesProblem bp = bayes_problem(problem, c.emulate_conditions);
  // A target of several specimens is their mean curve: what such a mean gives is measured on the
  // replicates' curves (summaries.hpp, mean_curve_offset).
  const int specimens = static_cast<int>(std::lround(problem.target_replicas));
  if (specimens > o.replicates)
    throw SpecError(fmt::format("--target-replicas {}: a target that is the mean curve of {} specimens needs at least as many "
                                "replicate runs to measure what such a mean does, and --replicates is {}",
                                problem.target_replicas, specimens, o.replicates));
  if (o.posterior_replicates > 0 && specimens > o.posterior_replicates)
    throw SpecError(fmt::format("--target-replicas {}: a target that is the mean curve of {} specimens needs at least as many "
                                "replicate runs where the noise is measured, and --posterior-replicates is {}",
                                problem.target_replicas, specimens, o.posterior_replicates));
  o.mean_curve_offset = [&](const std::vector<DesignPoint>& replicates) {
    std::vector<double> out;
    for (size_t t = 0; t < problem.targets.size(); ++t) {
      const LabCurve& lab = problem.targets[t];
      std::vector<std::vector<double>> q;
      for (const DesignPoint& d : replicates) q.push_back(sim.curves().at(d.request.seed_index).q_pa.at(t));
      if (specimens > static_cast<int>(q.size()))
        throw SpecError(fmt::format("--target-replicas {}: a target that is the mean curve of {} specimens needs at least as many usable "
                                    "replicate runs to measure what such a mean does, and {} of {} are (raise --replicates)",
                                    problem.target_replicas, specimens, q.size(), o.replicates));
      const std::vector<double> off = mean_curve_offset(lab.axial_strain, q, specimens, lab_summary_names(lab).size(), c.first_seed + t);
      out.insert(out.end(), off.begin(), off.end());
    }
    return out;
  };

  if (const std::string w = blas_reproducibility_warning(); !w.empty()) std::fprintf(stderr, "%s\n", w.c_str());
  const bool tty = isatty(fileno(stderr));
  const auto start = std::chrono::steady_clock::now();
  auto log = [&](const std::string& m) {
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    std::fprintf(stderr, "[%5.0f s] %s\n", s, m.c_str());
  };
  const size_t condition_inputs = bp.has_conditions() ? bp.block_conditions.front().size() : 0;
  const int initial_runs = o.initial_design_runs(problem.parameters.size() + condition_inputs);
  std::fprintf(stderr, "demcal bayes: %zu parameters, %zu targets (%zu summaries)%s, %d replicates%s, %d initial runs, up to %d rounds of %d\n",
               problem.parameters.size(), problem.targets.size(), bp.observed.size(),
               bp.has_conditions() ? fmt::format(", {} conditions as emulator inputs (one target per run)", condition_inputs).c_str() : "",
               o.replicates,
               o.posterior_replicates > 0 ? fmt::format(" and {} more at the first posterior's median", o.posterior_replicates).c_str() : "",
               initial_runs, o.max_rounds, o.batch_runs);
  if (tty)
    sim.set_progress([&](size_t done, size_t total, double eta) {
      std::fprintf(stderr, "\r\033[K  runs %zu of %zu, %.0f s left", done, total, eta);
      if (done == total) std::fprintf(stderr, "\r\033[K");
      std::fflush(stderr);
    });
  const BatchSimulator simulate = [&sim](const std::vector<RunRequest>& r) { return sim(r); };
  const BayesResult res = bayes_calibrate(bp, simulate, o, log);
  const long design_simulations = sim.simulations_run() + sim.simulations_cached();

  // Posterior predictive: DEM runs at thinned posterior draws, fresh seeds.
  std::vector<DemSimulator::RunCurves> predictive;
  if (c.predictive_runs > 0) {
    std::vector<RunRequest> req;
    const auto draws = predictive_draws(res, c.predictive_runs);
    for (size_t k = 0; k < draws.size(); ++k) req.push_back({draws[k], kPredictiveSeedIndex + static_cast<long>(k), "predictive"});
    const auto out = sim(req);
    for (size_t k = 0; k < req.size(); ++k)
      if (out[k].ok) predictive.push_back(sim.curves().at(req[k].seed_index));
    log(fmt::format("predictive: {} runs at posterior draws, {} usable", req.size(), predictive.size()));
  }
  const std::vector<PredictiveBand> bands = predictive_bands(problem, predictive);
  const SobolTable sobol = emulator_sobol(res, kSobolBaseSize, c.first_seed, bp.summary_names);

  const fs::path dir(c.out_dir);
  write_text_atomically((dir / "design.csv").string(), design_csv(problem, bp, res, sim));
  write_text_atomically((dir / "posterior_samples.csv").string(), posterior_samples_csv(problem, res));
  write_text_atomically((dir / "posterior_summary.csv").string(), posterior_summary_csv(problem, res, res.runs));
  write_text_atomically((dir / "sobol.csv").string(), sobol_csv(problem, sobol));
  write_text_atomically((dir / "predictive.csv").string(), predictive_csv(problem, bands));
  write_text_atomically((dir / "posterior.json").string(),
                        posterior_json(problem, bp, o, res, design_simulations, res.runs, bands));
  // Over conditions, the emulators are the model of the material `demcal predict` reads at new tests;
  // a folder reused by a plain calibration must not keep an older one.
  if (bp.has_conditions())
    write_text_atomically((dir / "emulators.json").string(), condition_emulator_json(condition_emulator(problem, res, kEmulatorDraws)));
  else
    fs::remove(dir / "emulators.json");

  BayesReport rep;
  rep.command = c.command, rep.spec_path = problem.spec_path, rep.physics_id = kPhysicsId, rep.db_path = registry.path();
  rep.target_states_md = c.target_states_md;
  rep.blas = blas_library();
  rep.stop_reason = res.stop_reason;
  const auto pp = physical_posterior(problem, res);
  for (size_t j = 0; j < pp.size(); ++j) {
    const Parameter& p = problem.parameters[j];
    rep.parameters.push_back({p.name, p.lower, p.upper, p.log_scale, pp[j].mean, pp[j].sd, pp[j].q05, pp[j].q50, pp[j].q95,
                              pp[j].map, res.posterior[j].rhat, res.posterior[j].ess, res.posterior[j].identification.text()});
    if (verdicts) verdicts->push_back(res.posterior[j].identification.verdict());
    if (!res.posterior[j].identification.identified() || !res.posterior[j].identification.notes.empty())
      std::fprintf(stderr, "note: %s %s\n", p.name.c_str(), res.posterior[j].identification.text().c_str());
  }
  const auto at_map = res.likelihood.at(res.map);
  for (size_t k = 0; k < bp.observed.size(); ++k) {
    const double offset = res.mean_curve_offset.empty() ? 0.0 : res.mean_curve_offset[k];
    rep.summaries.push_back({bp.summary_names[k], bp.observed[k], at_map.mean[k] + offset, std::sqrt(at_map.variance[k]),
                             std::sqrt(res.noise_covariance[k][k])});
  }
  if (!res.mean_curve_offset.empty()) {
    std::string offsets;
    for (size_t k = 0; k < bp.observed.size(); ++k)
      if (res.mean_curve_offset[k] != 0) offsets += fmt::format("{}{} {:+.4f}", offsets.empty() ? "" : ", ", bp.summary_names[k], res.mean_curve_offset[k]);
    rep.summaries_note = fmt::format(
        "Each lab curve is the mean curve of {} specimens, which peaks lower than its specimens do. The emulators model one run, "
        "so the emulated values are one run's plus what a mean curve of {} runs adds, measured on 1000 random {}-run subsets of the "
        "replicates: {}.",
        specimens, specimens, specimens, offsets.empty() ? "nothing" : offsets);
  }
  rep.dem_runs = res.runs, rep.simulations = design_simulations;
  rep.predictive_simulations = sim.simulations_run() + sim.simulations_cached() - design_simulations;
  for (const DesignPoint& d : res.design) rep.failed_runs += !d.result.ok;
  rep.replicates = o.replicates, rep.replicates_ok = res.replicates_ok, rep.posterior_replicates = o.posterior_replicates;
  rep.initial_runs = initial_runs;
  if (bp.has_conditions()) rep.conditions_md = target_conditions_markdown(target_conditions(problem), problem.targets.size());
  rep.adaptive_rounds = res.adaptive_rounds;
  rep.chains = static_cast<int>(res.chains.chains.size());
  rep.draws_per_chain = res.chains.chains.empty() ? 0 : static_cast<int>(res.chains.chains[0].size());
  rep.loo_fraction_within_3 = res.loo_fraction_within_3, rep.max_variance_ratio_hpd = res.max_variance_ratio_hpd;
  rep.fit_p = res.map_chi2_p, rep.model_error = res.model_error;
  for (int dom = 0; dom < 2; ++dom)
    for (size_t k = 0; k < sobol.outputs.size(); ++k)
      for (size_t j = 0; j < problem.parameters.size(); ++j) {
        const SobolIndices& x = (dom == 0 ? sobol.prior : sobol.posterior)[k];
        rep.sobol.push_back({sobol.outputs[k], problem.parameters[j].name, dom == 0 ? "prior" : "posterior", x.first[j],
                             x.first_low[j], x.first_high[j], x.total[j], x.total_low[j], x.total_high[j]});
      }
  for (size_t t = 0; t < problem.targets.size(); ++t) {
    const LabCurve& lab = problem.targets[t];
    rep.bands.push_back({lab.path, lab.confining_pa, lab.axial_strain, lab.q_pa, bands[t].q05, bands[t].q50, bands[t].q95,
                         lab.volumetric_strain, bands[t].ev05, bands[t].ev50, bands[t].ev95, bands[t].q_coverage,
                         bands[t].ev_coverage, bands[t].runs, lab.shear_box});
  }
  write_bayes_report(c.out_dir, rep);
  if (res.model_error)
    std::fprintf(stderr, "warning: model error: at the MAP the lab summaries lie outside what the emulated model gives "
                         "within the packing noise (p = %.2g); the posterior describes the nearest fit, not a good one\n",
                 res.map_chi2_p);
  std::fprintf(stderr, "%ld DEM runs (%ld simulations, %ld simulated now, the rest from the database); %s\n", res.runs,
               design_simulations, sim.simulations_run(), res.stop_reason.c_str());
  for (const PredictiveBand& b : bands)
    if (b.runs > 0) std::fprintf(stderr, "predictive band (90 %%) covers %.0f %% of the lab q points\n", 100 * b.q_coverage);
  std::printf("posterior: %s\ndesign: %s\nreport: %s\n", (dir / "posterior_summary.csv").c_str(), (dir / "design.csv").c_str(),
              (dir / "report.md").c_str());
  return 0;
}

}  // namespace demcal
