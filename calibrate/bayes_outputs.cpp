#include "bayes_outputs.hpp"

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>

#include "prediction.hpp"
#include "study.hpp"

namespace demcal {

namespace {
std::string num(double x) { return std::isfinite(x) ? fmt::format("{:.10g}", x) : "nan"; }
nlohmann::ordered_json finite_or_null(double x) { return std::isfinite(x) ? nlohmann::ordered_json(x) : nlohmann::ordered_json(); }
}  // namespace

PhysicalPosterior draw_summary(const std::vector<double>& v) {
  PhysicalPosterior pp;
  for (double x : v) pp.mean += x / v.size();
  for (double x : v) pp.sd += (x - pp.mean) * (x - pp.mean) / (v.size() - 1);
  pp.sd = std::sqrt(pp.sd);
  pp.q05 = sample_quantile(v, 0.05), pp.q50 = sample_quantile(v, 0.5), pp.q95 = sample_quantile(v, 0.95);
  return pp;
}

std::vector<PhysicalPosterior> physical_posterior(const CalibrationProblem& pr, const BayesResult& r) {
  std::vector<PhysicalPosterior> out;
  for (size_t j = 0; j < pr.parameters.size(); ++j) {
    std::vector<double> v;
    for (const auto& c : r.chains.chains)
      for (const auto& p : c) v.push_back(from_unit(pr.parameters[j], p[j]));
    PhysicalPosterior pp = draw_summary(v);
    pp.map = from_unit(pr.parameters[j], r.map[j]);
    out.push_back(pp);
  }
  return out;
}

SobolTable emulator_sobol(const BayesResult& r, size_t base_size, uint64_t seed, const std::vector<std::string>& names) {
  const EmulatedLikelihood& like = r.likelihood;
  const size_t d = r.map.size();
  const VectorFunction f = [&like](const std::vector<double>& u) { return like.means(u); };
  SobolTable t;
  t.outputs = names;
  t.prior = sobol_indices(f, d, names.size(), {}, base_size, seed);
  std::vector<std::vector<double>> marginals(d);
  for (const auto& c : r.chains.chains)
    for (size_t i = 0; i < c.size(); i += 4)
      for (size_t j = 0; j < d; ++j) marginals[j].push_back(c[i][j]);
  t.posterior = sobol_indices(f, d, names.size(), marginals, base_size, seed + 1);
  return t;
}

std::vector<std::vector<double>> predictive_draws(const BayesResult& r, int count) {
  return interleaved_picks(r.chains.chains, count);
}

std::vector<PredictiveBand> predictive_bands(const CalibrationProblem& pr, const std::vector<DemSimulator::RunCurves>& runs) {
  std::vector<PredictiveBand> bands;
  for (size_t t = 0; t < pr.targets.size(); ++t) {
    const LabCurve& lab = pr.targets[t];
    PredictiveBand b;
    size_t inside_q = 0, inside_ev = 0;
    for (size_t i = 0; i < lab.axial_strain.size(); ++i) {
      std::vector<double> q, ev;
      for (const auto& rc : runs)
        if (t < rc.q_pa.size() && !rc.q_pa[t].empty()) q.push_back(rc.q_pa[t][i]), ev.push_back(rc.ev[t][i]);
      b.runs = static_cast<int>(q.size());
      b.q05.push_back(sample_quantile(q, 0.05)), b.q50.push_back(sample_quantile(q, 0.5)), b.q95.push_back(sample_quantile(q, 0.95));
      b.ev05.push_back(sample_quantile(ev, 0.05)), b.ev50.push_back(sample_quantile(ev, 0.5)), b.ev95.push_back(sample_quantile(ev, 0.95));
      inside_q += lab.q_pa[i] >= b.q05.back() && lab.q_pa[i] <= b.q95.back();
      if (!lab.volumetric_strain.empty())
        inside_ev += lab.volumetric_strain[i] >= b.ev05.back() && lab.volumetric_strain[i] <= b.ev95.back();
    }
    b.q_coverage = static_cast<double>(inside_q) / lab.axial_strain.size();
    if (!lab.volumetric_strain.empty()) b.ev_coverage = static_cast<double>(inside_ev) / lab.axial_strain.size();
    bands.push_back(std::move(b));
  }
  return bands;
}

std::string design_csv(const CalibrationProblem& pr, const BayesProblem& bp, const BayesResult& r, const DemSimulator& sim) {
  std::string s = "run,round,seed_index,seeds";
  for (const Parameter& p : pr.parameters) s.append(",").append(p.name);
  s += ",status";
  for (const std::string& n : bp.summary_names) s.append(",").append(n);
  s += ",run_keys\n";
  for (size_t k = 0; k < r.design.size(); ++k) {
    const DesignPoint& d = r.design[k];
    std::string seeds, keys;
    if (auto it = sim.curves().find(d.request.seed_index); it != sim.curves().end()) {
      for (uint64_t x : it->second.seeds) seeds.append(seeds.empty() ? "" : " ").append(std::to_string(x));
      for (const std::string& x : it->second.keys) keys.append(keys.empty() ? "" : " ").append(x);
    }
    s += fmt::format("{},{},{},{}", k + 1, d.request.round, d.request.seed_index, seeds);
    for (double x : sim.physical(d.request.unit)) s.append(",").append(num(x));
    s.append(",").append(csv_field(d.result.status));
    // A run of one target (control inputs) fills that target's columns only.
    const size_t per_run = d.result.summaries.size();
    const size_t first = d.request.block >= 0 ? static_cast<size_t>(d.request.block) * per_run : 0;
    for (size_t j = 0; j < bp.summary_names.size(); ++j)
      s.append(",").append(j >= first && j < first + per_run ? num(d.result.summaries[j - first]) : "");
    s.append(",").append(keys + "\n");
  }
  return s;
}

std::string posterior_samples_csv(const CalibrationProblem& pr, const BayesResult& r) {
  // The prior is uniform on the (normalised) box, so the log posterior is the log likelihood up to a constant.
  std::string s = "chain,iteration";
  for (const Parameter& p : pr.parameters) s.append(",").append(p.name);
  s += ",log_post,log_lik,emulator_variance_ratio\n";
  for (size_t c = 0; c < r.chains.chains.size(); ++c)
    for (size_t i = 0; i < r.chains.chains[c].size(); ++i) {
      const auto& u = r.chains.chains[c][i];
      s += fmt::format("{},{}", c + 1, i + 1);
      for (size_t j = 0; j < u.size(); ++j) s.append(",").append(num(from_unit(pr.parameters[j], u[j])));
      const auto t = r.likelihood.at(u);
      s.append(",").append(num(r.chains.log_density[c][i])).append(",").append(num(t.log_likelihood)).append(",").append(num(t.variance_ratio)).append("\n");
    }
  return s;
}

std::string posterior_summary_csv(const CalibrationProblem& pr, const BayesResult& r, long dem_runs) {
  const auto pp = physical_posterior(pr, r);
  std::string s = "parameter,mean,sd,q05,q50,q95,rhat,ess,map,laplace_sd,dem_runs,identification\n";
  for (size_t j = 0; j < pp.size(); ++j) {
    const ParameterPosterior& u = r.posterior[j];
    const Parameter& p = pr.parameters[j];
    // The Laplace sd is in the normalised space: carried to physical units by the scale's slope at the MAP.
    const double slope = p.log_scale ? pp[j].map * std::log(p.upper / p.lower) : (p.upper - p.lower);
    s += fmt::format("{},{},{},{},{},{},{},{},{},{},{},{}\n", p.name, num(pp[j].mean), num(pp[j].sd), num(pp[j].q05),
                     num(pp[j].q50), num(pp[j].q95), num(u.rhat), num(u.ess), num(pp[j].map), num(u.laplace_sd * slope),
                     dem_runs, csv_field(u.identification.text()));
  }
  return s;
}

std::string sobol_csv(const CalibrationProblem& pr, const SobolTable& t) {
  std::string s = "output,parameter,domain,S1,S1_low,S1_high,ST,ST_low,ST_high\n";
  for (int dom = 0; dom < 2; ++dom) {
    const auto& table = dom == 0 ? t.prior : t.posterior;
    for (size_t k = 0; k < t.outputs.size(); ++k)
      for (size_t j = 0; j < pr.parameters.size(); ++j) {
        const SobolIndices& x = table[k];
        s += fmt::format("{},{},{},{},{},{},{},{},{}\n", t.outputs[k], pr.parameters[j].name, dom == 0 ? "prior" : "posterior",
                         num(x.first[j]), num(x.first_low[j]), num(x.first_high[j]), num(x.total[j]), num(x.total_low[j]),
                         num(x.total_high[j]));
      }
  }
  return s;
}

std::string predictive_csv(const CalibrationProblem& pr, const std::vector<PredictiveBand>& bands) {
  std::string s = "target,confining_pa,axial_strain,q_lab_pa,q05_pa,q50_pa,q95_pa,ev_lab,ev05,ev50,ev95\n";
  for (size_t t = 0; t < bands.size(); ++t) {
    const LabCurve& lab = pr.targets[t];
    for (size_t i = 0; i < lab.axial_strain.size(); ++i)
      s += fmt::format("{},{},{},{},{},{},{},{},{},{},{}\n", csv_field(lab.path), num(lab.confining_pa), num(lab.axial_strain[i]),
                       num(lab.q_pa[i]), num(bands[t].q05[i]), num(bands[t].q50[i]), num(bands[t].q95[i]),
                       lab.volumetric_strain.empty() ? "" : num(lab.volumetric_strain[i]), num(bands[t].ev05[i]),
                       num(bands[t].ev50[i]), num(bands[t].ev95[i]));
  }
  return s;
}

std::string posterior_json(const CalibrationProblem& pr, const BayesProblem& bp, const BayesOptions& o, const BayesResult& r,
                           long simulations, long dem_runs, const std::vector<PredictiveBand>& bands) {
  using json = nlohmann::ordered_json;
  const auto pp = physical_posterior(pr, r);
  json j;
  j["method"] = "bayes: calibrate-emulate-sample (Gaussian-process emulators of the curve summaries, MCMC)";
  json params = json::object();
  for (size_t k = 0; k < pp.size(); ++k) {
    const ParameterPosterior& u = r.posterior[k];
    params[pr.parameters[k].name] = {{"mean", pp[k].mean},        {"sd", pp[k].sd},     {"q05", pp[k].q05},
                                     {"q50", pp[k].q50},          {"q95", pp[k].q95},   {"map", pp[k].map},
                                     {"rhat", finite_or_null(u.rhat)}, {"ess", finite_or_null(u.ess)},
                                     {"identification", u.identification.text()},
                                     {"lower", pr.parameters[k].lower}, {"upper", pr.parameters[k].upper},
                                     {"scale", pr.parameters[k].log_scale ? "log" : "linear"}};
  }
  j["parameters"] = params;
  j["dem_runs"] = dem_runs;
  j["simulations"] = simulations;
  j["replicates"] = o.replicates;
  j["posterior_replicates"] = o.posterior_replicates;
  j["replicates_ok"] = r.replicates_ok;
  j["adaptive_rounds"] = r.adaptive_rounds;
  j["stop"] = r.stop_reason;
  j["converged"] = r.converged;
  j["last_round_quantile_shift"] = r.last_shift;
  const auto at_map = r.likelihood.at(r.map);
  json summaries = json::array();
  for (size_t k = 0; k < bp.summary_names.size(); ++k)
    summaries.push_back({{"name", bp.summary_names[k]},
                         {"observed", bp.observed[k]},
                         {"emulated_at_map", at_map.mean[k]},
                         {"mean_curve_offset", r.mean_curve_offset.empty() ? 0.0 : r.mean_curve_offset[k]},
                         {"emulator_sd_at_map", std::sqrt(at_map.variance[k])},
                         {"packing_noise_sd", std::sqrt(r.noise_covariance[k][k])},
                         {"likelihood_scale_factor", r.inflation[k]},
                         {"student_t_dof", r.dof[k]}});
  j["summaries"] = summaries;
  j["model_check"] = {{"chi2_at_map", r.map_chi2},
                      {"dof", bp.summary_names.size()},
                      {"p_value", r.map_chi2_p},
                      {"model_error", r.model_error}};
  j["emulator"] = {{"loo_fraction_within_3", r.loo_fraction_within_3}, {"max_variance_ratio_hpd", r.max_variance_ratio_hpd}};
  json acc = json::array();
  for (double a : r.chains.acceptance) acc.push_back(a);
  j["chains"] = {{"count", r.chains.chains.size()},
                 {"draws_per_chain", r.chains.chains.empty() ? 0 : r.chains.chains[0].size()},
                 {"acceptance", acc}};
  json pred = json::array();
  for (size_t t = 0; t < bands.size(); ++t)
    pred.push_back({{"target", pr.targets[t].path},
                    {"runs", bands[t].runs},
                    {"q_coverage_90", bands[t].q_coverage},
                    {"ev_coverage_90", finite_or_null(bands[t].ev_coverage)}});
  j["predictive"] = pred;
  return j.dump(2) + "\n";
}

}  // namespace demcal
