// The calibrate-emulate-sample loop (BAYES.md): replicates, the initial design, then rounds of
// emulators, posterior and a new batch until the stop rule; its parts are in bayes_*.cpp.
#include "bayes.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <stdexcept>
#include <map>
#include <optional>

#include "bayes_parts.hpp"
#include "openturns_setup.hpp"

namespace demcal {

using namespace bayes_parts;

bool BayesOptions::IsValid(size_t d, size_t per_block, std::string* error, size_t condition_blocks, size_t condition_inputs) const {
  auto fail = [&](const std::string& m) {
    if (error) *error = m;
    return false;
  };
  if (condition_blocks == 0 && replicates < static_cast<int>(per_block) + 3)
    return fail(fmt::format("replicates: {} runs cannot estimate the noise covariance of {} summaries per target (need at least {})",
                            replicates, per_block, per_block + 3));
  // Pooled over the blocks, S has R - B degrees of freedom; the inflation nu / (nu - p_b - 1) needs nu > p_b + 1.
  if (condition_blocks > 0 && replicates < static_cast<int>(condition_blocks + per_block) + 2)
    return fail(fmt::format("replicates: {} runs over {} targets cannot estimate the pooled noise covariance of {} summaries "
                            "(need at least {}: one per target and {} more)",
                            replicates, condition_blocks, per_block, condition_blocks + per_block + 2, per_block + 2));
  if (condition_blocks > 0 && noise_model == NoiseModel::student_t)
    return fail("the Student-t noise model is not offered with control inputs (the blocks share one pooled S)");
  if (condition_blocks > 0 && noise_varies)
    return fail("a noise that varies over the box is not offered with control inputs (the blocks share one pooled S)");
  if (condition_blocks > 0 && posterior_replicates > 0)
    return fail("noise measured at the posterior is not offered with control inputs (the blocks share one pooled S)");
  if (noise_varies && posterior_replicates > 0)
    return fail("a noise that varies over the box (S x g(u) about the centre) and the noise measured at the posterior are two ways to "
                "the same end: choose one");
  if (posterior_replicates < 0 || (posterior_replicates > 0 && posterior_replicates < static_cast<int>(per_block) + 3))
    return fail(fmt::format("posterior replicates: {} runs cannot estimate the noise covariance of {} summaries per target "
                            "(0, or at least {})", posterior_replicates, per_block, per_block + 3));
  if (condition_blocks > 0 && target_replicas > 1)
    return fail("a target that is the mean curve of several specimens is not offered with control inputs");
  const size_t inputs = d + condition_inputs;
  if (initial_runs != 0 && initial_runs < static_cast<int>(inputs) + 2)
    return fail(fmt::format("initial design: {} runs cannot fit a trend in {} {} (need at least {})", initial_runs, inputs,
                            condition_inputs ? "parameters and conditions" : "parameters", inputs + 2));
  if (batch_runs < 1 || max_rounds < 0) return fail("batch runs must be at least 1 and rounds at least 0");
  if (!(target_replicas >= 1)) return fail("target replicas: expected a number >= 1");
  if (chains.chains < 2 || chains.pilot < 10 || chains.draws < 10)
    return fail("chains: at least 2 chains, with 10 or more pilot steps and draws");
  const long first = replicates + initial_design_runs(inputs) + posterior_replicates;
  if (max_runs != 0 && max_runs < first)
    return fail(fmt::format("runs: a budget of {} runs does not pay for the {} replicates and initial design", max_runs, first));
  return true;
}

BayesResult bayes_calibrate(const BayesProblem& pr, const BatchSimulator& simulate, const BayesOptions& o,
                            const std::function<void(const std::string&)>& log) {
  const size_t d = pr.dimension, p = pr.observed.size();
  if (d == 0 || p == 0 || pr.summary_names.size() != p || pr.summary_block.size() != p)
    throw std::invalid_argument("bayes_calibrate: a problem needs parameters and one name and block per summary");
  std::map<int, size_t> blocks;
  for (int b : pr.summary_block) blocks[b] += 1;
  size_t per_block = 0;
  for (auto& [b, n] : blocks) per_block = std::max(per_block, n);
  const size_t condition_blocks = pr.block_conditions.size();
  const size_t condition_inputs = pr.has_conditions() ? pr.block_conditions.front().size() : 0;
  if (pr.has_conditions()) {
    if (condition_blocks != blocks.size() || condition_inputs == 0)
      throw std::invalid_argument("bayes_calibrate: control inputs need one condition vector (of at least one input) per block");
    for (size_t j = 0; j < p; ++j)
      if (pr.summary_block[j] != static_cast<int>(j / per_block) || blocks[pr.summary_block[j]] != per_block)
        throw std::invalid_argument("bayes_calibrate: with control inputs every block has the same summaries, block by block");
    for (const auto& x : pr.block_conditions)
      for (double v : x)
        if (x.size() != condition_inputs || !(v >= 0 && v <= 1))
          throw std::invalid_argument("bayes_calibrate: conditions must lie in [0, 1], the same count for every block");
  }
  std::string error;
  if (!o.IsValid(d, per_block, &error, condition_blocks, condition_inputs)) throw std::invalid_argument(error);
  use_openturns_deterministically();
  for (double v : pr.observed)
    if (!std::isfinite(v)) throw std::invalid_argument("bayes_calibrate: an observed summary is not finite");
  auto say = [&](const std::string& m) {
    if (log) log(m);
  };

  BayesResult res;
  long next_seed = 0;
  auto run = [&](const std::vector<Pick>& points, const std::string& round) {
    std::vector<RunRequest> req;
    for (const Pick& u : points) req.push_back({u.unit, next_seed++, round, u.block});
    const std::vector<RunResult> out = simulate(req);
    if (out.size() != req.size()) throw std::runtime_error("simulator returned the wrong number of results");
    for (size_t i = 0; i < req.size(); ++i)
      if (out[i].ok && out[i].summaries.size() != (req[i].block >= 0 ? per_block : p))
        throw std::runtime_error("simulator returned the wrong number of summaries");
    size_t failed = 0;
    for (size_t i = 0; i < req.size(); ++i) {
      res.design.push_back({req[i], out[i]});
      failed += !usable(out[i]);
    }
    res.runs += static_cast<long>(req.size());
    say(fmt::format("{}: {} runs{}", round, req.size(), failed ? fmt::format(", {} failed (kept in design.csv, left out of the fit)", failed) : ""));
  };

  // With control inputs the replicates go round the blocks, and the design's last coordinate picks
  // the block (a Latin hypercube's strata keep the blocks balanced).
  std::vector<Pick> centre;
  for (int i = 0; i < o.replicates; ++i)
    centre.push_back({std::vector<double>(d, 0.5), pr.has_conditions() ? static_cast<int>(i % condition_blocks) : -1});
  run(centre, "replicate");
  Noise noise = pr.has_conditions() ? measure_pooled_noise(pr, res.design) : measure_noise(pr, res.design, o.noise_model);
  std::vector<Pick> initial;
  for (std::vector<double> u : maximin_lhs(o.initial_design_runs(d + condition_inputs), pr.has_conditions() ? d + 1 : d, o.seed)) {
    int block = -1;
    if (pr.has_conditions()) {
      block = std::min(static_cast<int>(condition_blocks) - 1, static_cast<int>(u.back() * condition_blocks));
      u.pop_back();
    }
    initial.push_back({u, block});
  }
  run(initial, "initial");

  // A mean-curve target is compared with what a mean curve of as many runs gives (the emulators
  // model one run's summaries).
  std::vector<double> observed;
  Eigen::MatrixXd like_noise;
  std::vector<double> block_dof, nugget(p);
  // What the likelihood takes from a replicate group: its `count` runs from design index `from` on.
  auto use_noise = [&](size_t from, size_t count) {
    res.replicates_ok = noise.count;
    res.inflation = noise.inflation;
    res.dof = noise.dof;
    observed = pr.observed;
    if (o.mean_curve_offset && o.target_replicas > 1) {
      std::vector<DesignPoint> usable_replicates;
      for (size_t i = from; i < from + count; ++i)
        if (usable(res.design[i].result)) usable_replicates.push_back(res.design[i]);
      res.mean_curve_offset = o.mean_curve_offset(usable_replicates);
      if (res.mean_curve_offset.size() != p) throw std::runtime_error("mean_curve_offset: one offset per summary expected");
      for (size_t j = 0; j < p; ++j) observed[j] -= res.mean_curve_offset[j];
    }
    like_noise = noise.scale / o.target_replicas;
    block_dof = noise.block_dof;
    if (o.ignore_noise) like_noise = Eigen::MatrixXd::Identity(p, p) * 1e-12, block_dof.assign(block_dof.size(), 0.0);
    for (size_t j = 0; j < p; ++j) nugget[j] = noise.sample(j, j);
  };
  use_noise(0, static_cast<size_t>(o.replicates));
  std::optional<Noise> centre_noise;  // set once the noise is measured again at the posterior

  Posterior post;
  for (int round = 0;; ++round) {
    std::vector<GaussianProcess> emulators = fit_emulators(pr, res.design, noise, {}, centre_noise ? &*centre_noise : nullptr);
    NoiseShape shape;
    if (o.noise_varies) {
      shape = fit_noise_shape(emulators, d);
      emulators = fit_emulators(pr, res.design, noise, shape, centre_noise ? &*centre_noise : nullptr);
    }
    res.likelihood = EmulatedLikelihood(std::move(emulators), like_noise, noise.blocks, block_dof, nugget, observed,
                                        pr.block_conditions, shape);
    res.likelihood.set_emulator_variance(o.emulator_variance_in_likelihood);
    post = sample_posterior(res.likelihood, res.design, d, o.chains, o.seed * 7919 + round);
    res.quantile_history.push_back(quantiles_of(post.chains, d));
    double max_ratio = 0;
    for (const auto& u : hpd_draws(post.chains, 0.9)) {
      const auto t = res.likelihood.at(u);
      const double factor = res.likelihood.noise_shape().factor(u);
      for (size_t j = 0; j < p; ++j) max_ratio = std::max(max_ratio, t.variance[j] / (nugget[j] * factor));
    }
    res.max_variance_ratio_hpd = max_ratio;
    std::string q;
    for (size_t j = 0; j < d; ++j)
      q += fmt::format(" u{}: {:.3f} [{:.3f}, {:.3f}]", j, res.quantile_history.back()[3 * j + 1], res.quantile_history.back()[3 * j],
                       res.quantile_history.back()[3 * j + 2]);
    std::string shape_text;
    if (o.noise_varies) {
      shape_text = "; noise slope";
      for (double b : res.likelihood.noise_shape().slope) shape_text += fmt::format(" {:+.2f}", b);
    }
    say(fmt::format("fit {} ({} runs): posterior median [90 %]{}; emulator variance / noise over the 90 % HPD at most {:.2f}{}", round,
                    res.runs, q, max_ratio, shape_text));
    if (o.posterior_replicates > 0 && !centre_noise) {
      // The noise again where the posterior is; the fit is redone on it before any round is judged.
      std::vector<double> median(d);
      for (size_t j = 0; j < d; ++j) median[j] = res.quantile_history.back()[3 * j + 1];
      const size_t from = res.design.size();
      run(std::vector<Pick>(static_cast<size_t>(o.posterior_replicates), Pick{median, -1}), kPosteriorReplicateRound);
      const std::vector<DesignPoint> here(res.design.begin() + static_cast<long>(from), res.design.end());
      centre_noise = std::move(noise);
      noise = measure_noise(pr, here, o.noise_model);
      noise.location = median;
      use_noise(from, here.size());
      res.quantile_history.pop_back();
      --round;
      continue;
    }
    if (round >= 1) {
      const auto& now = res.quantile_history.back();
      const auto& before = res.quantile_history[res.quantile_history.size() - 2];
      double shift = 0;
      for (size_t j = 0; j < d; ++j) {
        const double width = std::max(1e-9, before[3 * j + 2] - before[3 * j]);
        for (int k = 0; k < 3; ++k) shift = std::max(shift, std::abs(now[3 * j + k] - before[3 * j + k]) / width);
      }
      res.last_shift = shift;
      if (shift < 0.1 && max_ratio < 0.1) {
        res.stop = BayesStop::converged;
        res.stop_reason = fmt::format("converged: the quantiles moved at most {:.2f} of their 90 % width and the emulator variance is below a tenth of the noise", shift);
        break;
      }
    }
    if (round >= o.max_rounds) {
      res.stop = BayesStop::round_limit;
      res.stop_reason = fmt::format("round limit: {} adaptive rounds", o.max_rounds);
      break;
    }
    if (o.max_runs != 0 && res.runs + o.batch_runs > o.max_runs) {
      res.stop = BayesStop::run_budget;
      res.stop_reason = fmt::format("run budget: {} runs made, a batch of {} would pass {}", res.runs, o.batch_runs, o.max_runs);
      break;
    }
    const auto batch = next_batch(res.likelihood, post.chains, res.design, o.batch_runs);
    if (batch.empty()) {
      res.stop = BayesStop::no_candidates;
      res.stop_reason = "no candidate left outside the exclusion radius of earlier runs";
      break;
    }
    res.adaptive_rounds = round + 1;
    run(batch, fmt::format("adaptive {}", round + 1));
  }

  res.chains = post.chains;
  res.map = post.map;
  res.posterior = summarise(post, d);
  mark_unsettled(res);
  res.noise_covariance.assign(p, std::vector<double>(p));
  for (size_t i = 0; i < p; ++i)
    for (size_t j = 0; j < p; ++j) res.noise_covariance[i][j] = noise.sample(i, j);
  size_t within = 0, count = 0;
  for (const GaussianProcess& gp : res.likelihood.emulators())
    for (double z : gp.leave_one_out_z()) within += std::abs(z) <= 3, ++count;
  res.loo_fraction_within_3 = count ? static_cast<double>(within) / count : 0;
  const auto at_map = res.likelihood.at(res.map);
  res.map_chi2 = at_map.chi2;
  res.map_chi2_p = at_map.fit_p;
  res.model_error = res.map_chi2_p < kModelErrorP;
  return res;
}

}  // namespace demcal
