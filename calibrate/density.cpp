#include "density.hpp"

#include <filesystem>

#include "problem.hpp"
#include "run_outputs.hpp"

#include <nlohmann/json.hpp>

#include <fmt/format.h>
#include <gsl/gsl_errno.h>
#include <gsl/gsl_roots.h>

#include <cmath>
#include <map>
#include <thread>

#include "physics_id.hpp"
#include "replication.hpp"
#include "simulator.hpp"
#include "triaxial.hpp"
#include "workers.hpp"

namespace demcal {

namespace {
// The protocol has no compression-only run, so an external engine's packing is its own triaxial
// test stopped just past the start of shearing; its e0 (summary.json, else the first row's void
// ratio) is the packing's void ratio, as demcal's compression gives it.
constexpr const char* kExternalStateStrain = "1e-4";

double external_void_ratio(const TriaxialSpec& base, double phi, uint64_t seed, std::string& why) {
  const TriaxialSpec spec = parse_spec(base.canonical_toml, base.source,
                                       {{"triaxial.compaction_friction_deg", fmt::format("{:.17g}", phi)},
                                        {"triaxial.final_axial_strain", kExternalStateStrain}});
  const TriaxialResult r = simulate_triaxial(spec, seed, run_key_for(spec, nullptr, seed, kPhysicsId));
  if (!r.ok()) why = r.outcome.reason;
  else if (!std::isfinite(r.e0)) why = "the simulator gave no void ratio (summary.json e0 or the curve's void_ratio column)";
  return why.empty() ? r.e0 : NAN;
}
}  // namespace

SampleStats void_ratio_after_compression(const TriaxialSpec& base, double phi, const std::vector<uint64_t>& seeds,
                                         int threads, std::string* failure) {
  TriaxialSpec spec = base;
  spec.compaction_friction_deg = phi;
  std::vector<double> e(seeds.size(), NAN);
  std::vector<std::string> why(seeds.size());
  std::vector<std::exception_ptr> bad_input(seeds.size());
  std::vector<std::thread> pool = start_workers(seeds.size(), threads, [&](size_t k) {
    Model model;
    try {
      if (spec.simulator.enabled()) {
        e[k] = external_void_ratio(base, phi, seeds[k], why[k]);
        return;
      }
      State s = prepare_sample(spec, seeds[k], model);
      why[k] = compress_isotropically(spec, model, s);
      if (why[k].empty()) e[k] = void_ratio(s);
    } catch (const SampleError&) {
      bad_input[k] = std::current_exception();  // the spec's fault: raised once the workers are done
    } catch (const std::exception& ex) {
      why[k] = ex.what();
    } catch (...) {
      why[k] = "unknown exception";
    }
  });
  for (auto& t : pool) t.join();
  for (const std::exception_ptr& b : bad_input)
    if (b) std::rethrow_exception(b);
  for (size_t k = 0; k < seeds.size(); ++k)
    if (!why[k].empty() && failure && failure->empty())
      *failure = fmt::format("seed {} at phi_iso {:.3g} deg: {}", seeds[k], phi, why[k]);
  return sample_stats(e);
}

namespace {
struct RootContext {
  const TriaxialSpec& spec;
  const std::vector<uint64_t>& seeds;
  int threads;
  double target = 0;
  Registry* registry = nullptr;
  long study_id = 0;
  std::map<double, SampleStats> cache{};
  std::vector<EvaluationRow> stored{};
  std::string failure{};
  int compressions = 0, reused = 0;

  static std::string parameters_json(double phi) {
    return nlohmann::ordered_json{{"triaxial.compaction_friction_deg", phi}}.dump();
  }
  SampleStats at(double phi) {
    auto it = cache.find(phi);
    if (it != cache.end()) return it->second;
    const std::string params = parameters_json(phi);
    for (const EvaluationRow& row : stored)
      if (row.parameters_json == params && Outcome::parse(row.status).ok()) {
        reused += static_cast<int>(seeds.size());
        return cache[phi] = stats_from_moments(static_cast<int>(seeds.size()), row.objective, row.replica_sd);
      }
    compressions += static_cast<int>(seeds.size());
    std::string why;
    SampleStats s = void_ratio_after_compression(spec, phi, seeds, threads, &why);
    if (failure.empty()) failure = why;
    if (registry) {
      EvaluationRow row;
      row.evaluation = static_cast<long>(stored.size()) + 1;
      row.stage = "density";
      row.parameters_json = params;
      for (uint64_t seed : seeds) row.seeds += fmt::format("{}{}", row.seeds.empty() ? "" : " ", seed);
      row.objective = s.mean, row.replica_sd = s.sd;
      row.status = (why.empty() ? Outcome{} : Outcome::failed(why)).text();
      row.simulated = static_cast<long>(seeds.size());
      registry->store_evaluation(study_id, row);
      stored.push_back(row);
    }
    return cache[phi] = s;
  }
};

double misfit(double phi, void* data) {
  auto& c = *static_cast<RootContext*>(data);
  const SampleStats s = c.at(phi);
  return std::isfinite(s.mean) ? s.mean - c.target : GSL_NAN;
}
}  // namespace

DensityResult target_density(const TriaxialSpec& spec, const DensityTarget& target, const std::vector<uint64_t>& seeds,
                             int threads, double tolerance_deg, Registry* registry, const std::string& physics_id) {
  DensityResult r;
  RootContext ctx{spec, seeds, threads};
  if (registry) {
    std::string id = spec.canonical_toml + "\nengine=" + physics_id + "\nseeds=";
    for (uint64_t seed : seeds) id += std::to_string(seed) + " ";
    ctx.registry = registry;
    ctx.study_id = registry->ensure_study("density", spec.source + " " + content_hash(id), "calibrate-density");
    ctx.stored = registry->evaluations(ctx.study_id);
  }
  r.e_min = ctx.at(0.0);
  r.e_max = ctx.at(90.0);
  auto finish = [&](Outcome outcome) {
    r.outcome = std::move(outcome);
    r.compressions = ctx.compressions;
    r.reused = ctx.reused;
    return r;
  };
  if (!ctx.failure.empty()) return finish(Outcome::failed(ctx.failure));
  r.target_void_ratio = target.void_ratio >= 0 ? target.void_ratio
                                               : r.e_max.mean - target.relative_density * (r.e_max.mean - r.e_min.mean);
  ctx.target = r.target_void_ratio;
  if (!(r.target_void_ratio >= r.e_min.mean && r.target_void_ratio <= r.e_max.mean))
    return finish(Outcome::failed(fmt::format("target void ratio {:.4f} is outside [e_min {:.4f}, e_max {:.4f}] of this sample",
                                              r.target_void_ratio, r.e_min.mean, r.e_max.mean)));

  gsl_set_error_handler_off();
  gsl_function f{&misfit, &ctx};
  gsl_root_fsolver* solver = gsl_root_fsolver_alloc(gsl_root_fsolver_brent);
  gsl_root_fsolver_set(solver, &f, 0.0, 90.0);
  int status = GSL_CONTINUE;
  for (int iter = 0; iter < 40 && status == GSL_CONTINUE; ++iter) {
    if (gsl_root_fsolver_iterate(solver) != GSL_SUCCESS || !ctx.failure.empty()) break;
    status = gsl_root_test_interval(gsl_root_fsolver_x_lower(solver), gsl_root_fsolver_x_upper(solver), tolerance_deg, 0.0);
  }
  r.phi_iso_deg = gsl_root_fsolver_root(solver);
  gsl_root_fsolver_free(solver);
  if (!ctx.failure.empty()) return finish(Outcome::failed(ctx.failure));
  r.e_reached = ctx.at(r.phi_iso_deg);
  return finish(status == GSL_SUCCESS ? Outcome{} : Outcome::failed("the root solver did not converge in 40 iterations"));
}

std::string density_json(const DensityResult& r) {
  auto stats = [](const SampleStats& s) {
    return nlohmann::ordered_json{{"mean", s.mean}, {"halfwidth95", s.halfwidth95}, {"n", s.n}};
  };
  nlohmann::ordered_json j;
  j["e_min"] = stats(r.e_min);
  j["e_max"] = stats(r.e_max);
  j["target_void_ratio"] = r.target_void_ratio;
  j["phi_iso_deg"] = r.phi_iso_deg;
  j["e_reached"] = stats(r.e_reached);
  j["compressions"] = r.compressions;
  j["compressions_from_database"] = r.reused;
  j["status"] = r.outcome.text();
  return j.dump(2) + "\n";
}

std::vector<TargetState> resolve_target_states(CalibrationProblem& pr, const std::vector<uint64_t>& seeds, int threads,
                                               Registry& registry, const std::string& physics_id,
                                               void (*log)(const std::string&)) {
  std::vector<TargetState> out;
  for (LabCurve& t : pr.targets) {
    if (!t.has_state()) continue;
    const std::string name = fmt::format("target {}@{:g}", t.path, t.confining_pa);
    for (const Parameter& p : pr.parameters)
      if (p.name == "triaxial.compaction_friction_deg")
        throw SpecError(name + ": its own state sets the compaction friction, so triaxial.compaction_friction_deg cannot be "
                        "calibrated beside it (drop the parameter or the target's e0 / relative_density)");
    std::vector<Override> o = pr.overrides;
    o.push_back({"triaxial.confining_pa", fmt::format("{:.17g}", t.confining_pa)});
    const TriaxialSpec spec = load_spec(pr.spec_path, o);
    if (spec.relative_density > 0)
      throw SpecError(name + ": the target gives its own state, and the spec sets triaxial.relative_density too (drop one)");
    TargetState st;
    st.file = t.path;
    st.confining_pa = t.confining_pa;
    st.by_relative_density = t.relative_density >= 0;
    st.requested = st.by_relative_density ? t.relative_density : t.void_ratio;
    st.density = target_density(spec, {t.void_ratio, t.relative_density}, seeds, threads, 0.1, &registry, physics_id);
    const DensityResult& d = st.density;
    const bool in_range = d.target_void_ratio >= d.e_min.mean && d.target_void_ratio <= d.e_max.mean;
    if (std::isfinite(d.e_min.mean) && std::isfinite(d.e_max.mean) && !in_range)
      throw SpecError(fmt::format(
          "{}: {} = {:g} (void ratio {:.4f}) is outside what this spec reaches at sigma3 = {:g} Pa: e from {:.4f} (e_min, "
          "compaction friction 0) to {:.4f} (e_max, 90 degrees, compaction rolling friction {:g}), over {} seeds. A looser "
          "state needs more resistance while compacting (triaxial.compaction_rolling_friction, with rolling stiffness) or "
          "other grains (sample.shape = \"clump\"); a denser one, a lower sample.initial_solid_fraction or friction",
          name, st.by_relative_density ? "relative_density" : "e0", st.requested, d.target_void_ratio, t.confining_pa,
          d.e_min.mean, d.e_max.mean, spec.compaction_rolling_friction, seeds.size()));
    if (!d.outcome.ok()) throw std::runtime_error(name + ": finding the compaction friction for its state: " + d.outcome.text());
    t.resolved_compaction_friction_deg = d.phi_iso_deg;
    if (log)
      log(fmt::format("{}: {} {:g}: e_min {:.4f}, e_max {:.4f}, target e {:.4f}, compaction friction {:.3f} deg (e reached {:.4f}; "
                      "{} compressions, {} from the database)",
                      name, st.by_relative_density ? "relative density" : "void ratio", st.requested, d.e_min.mean, d.e_max.mean,
                      d.target_void_ratio, d.phi_iso_deg, d.e_reached.mean, d.compressions, d.reused));
    out.push_back(std::move(st));
  }
  return out;
}

std::string target_states_markdown(const std::vector<TargetState>& states) {
  if (states.empty()) return "";
  std::string md =
      "## Each test at its own state\n\n"
      "Each of these targets' runs was compacted at the friction that brings the packing to the test's own state at the "
      "start of shearing, found before any run (the mean void ratio after isotropic compression over the seeds below, "
      "solved by Brent's method; e_min and e_max are the packings at compaction friction 0 and 90 degrees):\n\n"
      "| target | sigma3 (kPa) | matched | lab value | e_min | e_max | void ratio aimed at | compaction friction (deg) | e reached |\n"
      "|---|---|---|---|---|---|---|---|---|\n";
  for (const TargetState& s : states) {
    const DensityResult& d = s.density;
    md += fmt::format("| `{}` | {:g} | {} | {:g} | {:.4f} | {:.4f} | {:.4f} | {:.2f} | {:.4f} +- {:.4f} |\n",
                      lab_file_label(s.file), 1e-3 * s.confining_pa,
                      s.by_relative_density ? "relative density" : "void ratio", s.requested, d.e_min.mean, d.e_max.mean,
                      d.target_void_ratio, d.phi_iso_deg, d.e_reached.mean, d.e_reached.halfwidth95);
  }
  md += fmt::format("\nSeeds of the search: {} per evaluation; each run's own void ratio at the start of shearing is in its curve "
                    "(the first row's void_ratio).\n\n", states.front().density.e_reached.n);
  return md;
}

}  // namespace demcal
