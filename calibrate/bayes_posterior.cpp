// The posterior on the emulated likelihood: the MAP, the Laplace approximation, the chains and
// their summary; the predictive at new conditions; the verdict of a calibration still moving.
#include "bayes_parts.hpp"

#include <nlopt.hpp>
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <stdexcept>

#include "prediction.hpp"

namespace demcal {

double sample_quantile(std::vector<double> v, double q) {
  if (v.empty()) return NAN;
  std::sort(v.begin(), v.end());
  const double pos = q * (v.size() - 1);
  const size_t lo = static_cast<size_t>(std::floor(pos));
  const size_t hi = std::min(lo + 1, v.size() - 1);
  return v[lo] + (pos - lo) * (v[hi] - v[lo]);
}

namespace bayes_parts {

namespace {
std::vector<double> find_map(const EmulatedLikelihood& like, const std::vector<DesignPoint>& design, size_t d) {
  struct Data {
    const EmulatedLikelihood* like;
  } data{&like};
  auto f = [](unsigned n, const double* u, double*, void* v) {
    const double ll = static_cast<Data*>(v)->like->log_density(std::vector<double>(u, u + n));
    return std::isfinite(ll) ? -ll : 1e300;
  };
  // Global over the box (the emulator is cheap), then a local polish from the better of that and the
  // best design point.
  nlopt::opt global(nlopt::GN_DIRECT_L, static_cast<unsigned>(d));
  global.set_lower_bounds(std::vector<double>(d, 0.0));
  global.set_upper_bounds(std::vector<double>(d, 1.0));
  global.set_min_objective(f, &data);
  global.set_maxeval(static_cast<int>(300 * d));
  std::vector<double> u(d, 0.5);
  double fu = 0;
  try {
    global.optimize(u, fu);
  } catch (const std::exception&) {
  }
  fu = f(static_cast<unsigned>(d), u.data(), nullptr, &data);
  for (const DesignPoint& p : design) {
    const double fp = f(static_cast<unsigned>(d), p.request.unit.data(), nullptr, &data);
    if (fp < fu) fu = fp, u = p.request.unit;
  }
  nlopt::opt local(nlopt::LN_BOBYQA, static_cast<unsigned>(d));
  local.set_lower_bounds(std::vector<double>(d, 0.0));
  local.set_upper_bounds(std::vector<double>(d, 1.0));
  local.set_min_objective(f, &data);
  local.set_xtol_abs(1e-6);
  local.set_maxeval(static_cast<int>(200 * d));
  try {
    local.optimize(u, fu);
  } catch (const std::exception&) {
  }
  return u;
}

// Covariance of the Laplace approximation at u (central differences of the log density, inside the
// box); empty when the Hessian is not negative definite there (a MAP on a face, a flat direction).
Eigen::MatrixXd laplace_covariance(const EmulatedLikelihood& like, const std::vector<double>& u) {
  const size_t d = u.size();
  const double h = 1e-3;
  std::vector<double> c = u;
  for (double& x : c) x = std::clamp(x, 2 * h, 1 - 2 * h);
  auto f = [&](const std::vector<double>& v) { return like.log_density(v); };
  Eigen::MatrixXd hess(d, d);
  for (size_t i = 0; i < d; ++i)
    for (size_t j = i; j < d; ++j) {
      std::vector<double> pp = c, pm = c, mp = c, mm = c;
      pp[i] += h, pp[j] += h, pm[i] += h, pm[j] -= h, mp[i] -= h, mp[j] += h, mm[i] -= h, mm[j] -= h;
      hess(i, j) = hess(j, i) = (f(pp) - f(pm) - f(mp) + f(mm)) / (4 * h * h);
    }
  const Eigen::MatrixXd neg = -hess;
  const Eigen::LLT<Eigen::MatrixXd> llt(neg);
  if (llt.info() != Eigen::Success) return {};
  return llt.solve(Eigen::MatrixXd::Identity(d, d));
}


}  // namespace

Posterior sample_posterior(const EmulatedLikelihood& like, const std::vector<DesignPoint>& design, size_t d,
                           const ChainOptions& chain_options, uint64_t seed) {
  Posterior post;
  post.map = find_map(like, design, d);
  post.laplace = laplace_covariance(like, post.map);
  Eigen::MatrixXd proposal = Eigen::MatrixXd::Identity(d, d) * 0.05 * 0.05;
  bool laplace_usable = post.laplace.size() > 0;
  for (size_t j = 0; laplace_usable && j < d; ++j) laplace_usable = post.laplace(j, j) < 0.25;
  if (laplace_usable) proposal = post.laplace * (2.38 * 2.38 / d);
  // Chains start at the MAP, each moved by a Laplace standard deviation (at most 0.05 of the box)
  // in a random direction, so that R-hat compares chains that did not start at one point.
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> gauss(0.0, 1.0);
  std::vector<std::vector<double>> starts;
  for (int c = 0; c < chain_options.chains; ++c) {
    std::vector<double> s = post.map;
    for (size_t j = 0; j < d; ++j) {
      const double sd = laplace_usable ? std::min(0.05, std::sqrt(post.laplace(j, j))) : 0.05;
      s[j] = std::clamp(s[j] + sd * gauss(rng), 1e-3, 1 - 1e-3);
    }
    if (!std::isfinite(like.log_density(s))) s = post.map;
    starts.push_back(s);
  }
  const LogDensity ld = [&like](const std::vector<double>& u) { return like.log_density(u); };
  ChainOptions o = chain_options;
  o.seed = seed;
  // Chains that have not mixed (R-hat of 1.01 or more, fewer than 400 effective draws) run again,
  // twice as long, up to twice: the emulator is cheap, and a wide or curved posterior needs it.
  for (int attempt = 0;; ++attempt) {
    post.chains = sample_chains(ld, starts, proposal, std::vector<double>(d, 0.0), std::vector<double>(d, 1.0), o);
    bool mixed = true;
    for (size_t j = 0; j < d; ++j) mixed = mixed && post.chains.rhat[j] < 1.01 && post.chains.ess[j] >= 400;
    if (mixed || attempt == 2) break;
    o.draws *= 2, o.pilot *= 2;
  }
  return post;
}

namespace {
std::vector<double> pooled(const ChainResult& c, size_t j) {
  std::vector<double> v;
  for (const auto& chain : c.chains)
    for (const auto& p : chain) v.push_back(p[j]);
  return v;
}

}  // namespace

std::vector<double> quantiles_of(const ChainResult& c, size_t d) {
  std::vector<double> q;
  for (size_t j = 0; j < d; ++j) {
    const std::vector<double> v = pooled(c, j);
    q.push_back(sample_quantile(v, 0.05)), q.push_back(sample_quantile(v, 0.5)), q.push_back(sample_quantile(v, 0.95));
  }
  return q;
}

// The draws of the 90 % highest posterior density (by their log density).
std::vector<std::vector<double>> hpd_draws(const ChainResult& c, double mass) {
  std::vector<double> all;
  for (const auto& l : c.log_density) all.insert(all.end(), l.begin(), l.end());
  const double cut = sample_quantile(all, 1 - mass);
  std::vector<std::vector<double>> out;
  for (size_t k = 0; k < c.chains.size(); ++k)
    for (size_t i = 0; i < c.chains[k].size(); ++i)
      if (c.log_density[k][i] >= cut) out.push_back(c.chains[k][i]);
  return out;
}

std::vector<ParameterPosterior> summarise(const Posterior& post, size_t d) {
  std::vector<ParameterPosterior> out;
  for (size_t j = 0; j < d; ++j) {
    const std::vector<double> v = pooled(post.chains, j);
    ParameterPosterior p;
    double m = 0, s = 0;
    for (double x : v) m += x / v.size();
    for (double x : v) s += (x - m) * (x - m) / (v.size() - 1);
    p.mean = m, p.sd = std::sqrt(s);
    p.q05 = sample_quantile(v, 0.05), p.q50 = sample_quantile(v, 0.5), p.q95 = sample_quantile(v, 0.95);
    p.rhat = post.chains.rhat[j], p.ess = post.chains.ess[j];
    p.map = post.map[j];
    p.laplace_sd = post.laplace.size() ? std::sqrt(post.laplace(j, j)) : NAN;
    std::vector<std::string>& notes = p.identification.notes;
    const double width = p.q95 - p.q05;
    if (width > kUnidentifiedWidth)
      p.identification.not_identified = fmt::format("the 90 % interval spans {:.0f} % of the box (the prior's spans 90 %)", 100 * width);
    if (p.q05 < 0.01) notes.push_back("against the box's lower bound");
    if (p.q95 > 0.99) notes.push_back("against the box's upper bound");
    if (!(p.rhat < 1.01)) notes.push_back(fmt::format("chains not converged (R-hat {:.3f})", p.rhat));
    if (p.ess < 400) notes.push_back(fmt::format("few effective draws (ESS {:.0f})", p.ess));
    if (std::abs(p.mean - p.map) > 0.5 * p.sd) notes.push_back("non-Gaussian posterior (mean and MAP differ by more than half a sd)");
    out.push_back(p);
  }
  return out;
}

}  // namespace bayes_parts

using bayes_parts::with_conditions;

ConditionPrediction predict_at_conditions(const BayesResult& r, const std::vector<double>& x, int draws, uint64_t seed) {
  if (r.likelihood.block_conditions().empty()) throw std::invalid_argument("predict_at_conditions: the calibration has no control inputs");
  if (x.size() != r.likelihood.block_conditions().front().size())
    throw std::invalid_argument("predict_at_conditions: expected one value per condition");
  std::vector<double> noise;  // every block's S is the pooled one
  for (size_t k = 0; k < r.likelihood.emulators().size(); ++k) noise.push_back(r.noise_covariance[k][k] * r.inflation[k]);
  return emulated_prediction(r.likelihood.emulators(), noise, interleaved_picks(r.chains.chains, draws), x, seed);
}

ConditionPrediction emulated_prediction(const std::vector<GaussianProcess>& gps, const std::vector<double>& noise_variance,
                                        const std::vector<std::vector<double>>& draws, const std::vector<double>& x, uint64_t seed) {
  const size_t kinds = gps.size();
  if (noise_variance.size() != kinds) throw std::invalid_argument("emulated_prediction: expected one noise variance per emulator");
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> gauss(0.0, 1.0);
  std::vector<std::vector<double>> y(kinds);
  for (const std::vector<double>& u : draws) {
    const std::vector<double> z = with_conditions(u, x);
    for (size_t k = 0; k < kinds; ++k) {
      if (gps[k].dimension() != z.size()) throw std::invalid_argument("emulated_prediction: a draw and its conditions do not fit the emulator");
      double m = 0, v = 0;
      gps[k].predict(z.data(), m, v);
      y[k].push_back(m + std::sqrt(v + noise_variance[k]) * gauss(rng));
    }
  }
  ConditionPrediction out;
  for (size_t k = 0; k < kinds; ++k) {
    out.q05.push_back(sample_quantile(y[k], 0.05));
    out.q50.push_back(sample_quantile(y[k], 0.5));
    out.q95.push_back(sample_quantile(y[k], 0.95));
  }
  return out;
}

void mark_unsettled(BayesResult& res) {
  res.converged = res.stop == BayesStop::converged;
  // A posterior that still moved a lot in its last round, or rests where the emulator is much less
  // sure than the noise, is not an answer yet: nothing is reported identified (as least squares
  // does when its local stage did not converge).
  const bool unsettled = res.last_shift > kUnsettledShift || res.max_variance_ratio_hpd > kUnsettledVariance;
  if (!res.converged && unsettled) {
    const std::string why = fmt::format(
        "in the last round the quantiles moved {:.1f} of their 90 % width and the emulator variance over the 90 % HPD "
        "reached {:.1f} of the noise ({}); more rounds or runs are needed",
        res.last_shift, res.max_variance_ratio_hpd, res.stop_reason);
    for (ParameterPosterior& pp : res.posterior) pp.identification.not_converged = why;
  }
}

}  // namespace demcal
