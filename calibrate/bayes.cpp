#include "bayes.hpp"

#include <openturns/OT.hxx>

#include "openturns_setup.hpp"
#include "prediction.hpp"
#include "vec3.hpp"
#include <gsl/gsl_cdf.h>
#include <nlopt.hpp>
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <random>
#include <stdexcept>

namespace demcal {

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
  const long first = replicates + initial_design_runs(inputs);
  if (max_runs != 0 && max_runs < first)
    return fail(fmt::format("runs: a budget of {} runs does not pay for the {} replicates and initial design", max_runs, first));
  return true;
}

std::vector<std::vector<double>> maximin_lhs(size_t n, size_t d, uint64_t seed) {
  use_openturns_deterministically();
  OT::RandomGenerator::SetSeed(seed);
  const OT::ComposedDistribution box(OT::Collection<OT::Distribution>(d, OT::Uniform(0.0, 1.0)));
  OT::LHSExperiment lhs(box, n);
  lhs.setAlwaysShuffle(true);
  OT::MonteCarloLHS search(lhs, 1000, OT::SpaceFillingMinDist());
  const OT::Sample s = search.generate();
  std::vector<std::vector<double>> out(n, std::vector<double>(d));
  for (size_t i = 0; i < n; ++i)
    for (size_t j = 0; j < d; ++j) out[i][j] = s(i, j);
  return out;
}

EmulatedLikelihood::EmulatedLikelihood(std::vector<GaussianProcess> emulators, Eigen::MatrixXd noise,
                                       std::vector<std::vector<size_t>> blocks, std::vector<double> dof,
                                       std::vector<double> nugget, std::vector<double> observed,
                                       std::vector<std::vector<double>> block_conditions)
    : emulators_(std::move(emulators)), noise_(std::move(noise)), blocks_(std::move(blocks)), dof_(std::move(dof)),
      nugget_(std::move(nugget)), observed_(std::move(observed)), conditions_(std::move(block_conditions)) {}

namespace {
// The quadratic form r^T C^-1 r and log det C of a normal's covariance, by Cholesky; false when C
// is not positive definite.
bool normal_form(const Eigen::MatrixXd& c, const Eigen::VectorXd& r, double& q, double& log_det) {
  const Eigen::LLT<Eigen::MatrixXd> llt(c);
  if (llt.info() != Eigen::Success) return false;
  q = r.dot(llt.solve(r));
  log_det = 0;
  for (Eigen::Index i = 0; i < c.rows(); ++i) log_det += 2 * std::log(llt.matrixL()(i, i));
  return true;
}

std::vector<double> with_conditions(const std::vector<double>& u, const std::vector<double>& x) {
  std::vector<double> z = u;
  z.insert(z.end(), x.begin(), x.end());
  return z;
}
}  // namespace

std::vector<double> EmulatedLikelihood::means(const std::vector<double>& u) const {
  std::vector<double> m;
  if (conditions_.empty()) {
    for (const GaussianProcess& gp : emulators_) m.push_back(gp.mean(u.data()));
    return m;
  }
  for (const std::vector<double>& x : conditions_) {
    const std::vector<double> z = with_conditions(u, x);
    for (const GaussianProcess& gp : emulators_) m.push_back(gp.mean(z.data()));
  }
  return m;
}

// Control inputs: one normal over every block's summaries, the emulators' errors shared between
// blocks through their joint covariance at (u, x_b).
EmulatedLikelihood::Terms EmulatedLikelihood::at_conditions(const std::vector<double>& u) const {
  const size_t blocks = conditions_.size(), kinds = emulators_.size(), p = blocks * kinds;
  Terms t;
  t.mean.resize(p), t.variance.resize(p);
  t.block_variance_ratio.assign(blocks, 0.0);
  std::vector<std::vector<double>> points;
  for (const std::vector<double>& x : conditions_) points.push_back(with_conditions(u, x));
  Eigen::MatrixXd c = noise_;
  Eigen::VectorXd r(p), m;
  Eigen::MatrixXd v;
  for (size_t k = 0; k < kinds; ++k) {
    emulators_[k].predict_joint(points, m, v);
    for (size_t b = 0; b < blocks; ++b) {
      const size_t j = b * kinds + k;
      t.mean[j] = m(b), t.variance[j] = v(b, b);
      r(j) = observed_[j] - m(b);
      t.variance_ratio += v(b, b) / nugget_[j];
      t.block_variance_ratio[b] += v(b, b) / nugget_[j];
      if (emulator_variance_)
        for (size_t b2 = 0; b2 < blocks; ++b2) c(j, b2 * kinds + k) += v(b, b2);
    }
  }
  double q = 0, log_det = 0;
  if (!normal_form(c, r, q, log_det)) {
    t.log_likelihood = -INFINITY;
    return t;
  }
  t.log_likelihood = -0.5 * (q + log_det + p * std::log(2 * kPi));
  t.chi2 = q;
  t.fit_p = gsl_cdf_chisq_Q(q, static_cast<double>(p));
  return t;
}

EmulatedLikelihood::Terms EmulatedLikelihood::at(const std::vector<double>& u) const {
  if (!conditions_.empty()) return at_conditions(u);
  const size_t p = emulators_.size();
  Terms t;
  t.mean.resize(p), t.variance.resize(p);
  Eigen::MatrixXd c = noise_;
  Eigen::VectorXd r(p);
  for (size_t j = 0; j < p; ++j) {
    emulators_[j].predict(u.data(), t.mean[j], t.variance[j]);
    if (emulator_variance_) c(j, j) += t.variance[j];
    r(j) = observed_[j] - t.mean[j];
    t.variance_ratio += t.variance[j] / nugget_[j];
  }
  double min_p = 1;
  for (size_t b = 0; b < blocks_.size(); ++b) {
    const std::vector<size_t>& idx = blocks_[b];
    const size_t k = idx.size();
    Eigen::MatrixXd cb(k, k);
    Eigen::VectorXd rb(k);
    for (size_t i = 0; i < k; ++i) {
      rb(i) = r(idx[i]);
      for (size_t j = 0; j < k; ++j) cb(i, j) = c(idx[i], idx[j]);
    }
    double q = 0, log_det = 0;
    if (!normal_form(cb, rb, q, log_det)) {
      t.log_likelihood = -INFINITY;
      return t;
    }
    const double nu = dof_[b];
    if (nu > 0) {  // multivariate Student t; q / k ~ F(k, nu)
      t.log_likelihood += std::lgamma(0.5 * (nu + k)) - std::lgamma(0.5 * nu) - 0.5 * k * std::log(nu * kPi) - 0.5 * log_det -
                          0.5 * (nu + k) * std::log1p(q / nu);
      min_p = std::min(min_p, gsl_cdf_fdist_Q(q / k, static_cast<double>(k), nu));
    } else {
      t.log_likelihood += -0.5 * (q + log_det + k * std::log(2 * kPi));
      min_p = std::min(min_p, gsl_cdf_chisq_Q(q, static_cast<double>(k)));
    }
    t.chi2 += q;
  }
  t.fit_p = std::min(1.0, min_p * blocks_.size());
  return t;
}

double EmulatedLikelihood::log_density(const std::vector<double>& u) const {
  for (double x : u)
    if (!(x >= 0 && x <= 1)) return -INFINITY;
  return at(u).log_likelihood;
}

namespace {
bool usable(const RunResult& r) {
  if (!r.ok) return false;
  for (double v : r.summaries)
    if (!std::isfinite(v)) return false;
  return true;
}

}  // namespace

double sample_quantile(std::vector<double> v, double q) {
  if (v.empty()) return NAN;
  std::sort(v.begin(), v.end());
  const double pos = q * (v.size() - 1);
  const size_t lo = static_cast<size_t>(std::floor(pos));
  const size_t hi = std::min(lo + 1, v.size() - 1);
  return v[lo] + (pos - lo) * (v[hi] - v[lo]);
}

namespace {

struct Noise {
  Eigen::MatrixXd sample;    // S, block-diagonal
  Eigen::MatrixXd scale;     // the likelihood's: S x inflation
  std::vector<double> inflation, dof;  // per summary
  std::vector<std::vector<size_t>> blocks;
  std::vector<double> block_dof;
  std::vector<double> replicate_mean;
  int count = 0;
  double sample_dof = 0;            // of S: R - 1, or pooled over blocks R - B
  std::vector<int> block_count;     // with control inputs: usable replicates per block
};

// The floor and the zero check of S's diagonal, shared by both ways of measuring it.
void check_noise_diagonal(const BayesProblem& pr, Eigen::MatrixXd& sample) {
  for (Eigen::Index j = 0; j < sample.rows(); ++j)
    if (static_cast<size_t>(j) < pr.noise_floor_variance.size() && sample(j, j) < pr.noise_floor_variance[j])
      sample(j, j) = pr.noise_floor_variance[j];
  for (Eigen::Index j = 0; j < sample.rows(); ++j)
    if (!(sample(j, j) > 0))
      throw std::runtime_error("the packing noise of " + pr.summary_names[j] +
                               " measured zero over the replicates: are the replicate seeds all the same?");
}

// With control inputs: every replicate run is one block's, at the box's centre; S is pooled within
// the blocks (each about its own mean), the same matrix for every block.
Noise measure_pooled_noise(const BayesProblem& pr, const std::vector<DesignPoint>& replicates) {
  const size_t blocks = pr.block_conditions.size(), p = pr.observed.size(), kinds = p / blocks;
  Noise n;
  n.block_count.assign(blocks, 0);
  n.replicate_mean.assign(p, NAN);
  std::vector<std::vector<const RunResult*>> by_block(blocks);
  for (const DesignPoint& d : replicates)
    if (usable(d.result)) by_block.at(static_cast<size_t>(d.request.block)).push_back(&d.result);
  Eigen::MatrixXd pooled = Eigen::MatrixXd::Zero(kinds, kinds);
  int present = 0;
  for (size_t b = 0; b < blocks; ++b) {
    const auto& runs = by_block[b];
    n.block_count[b] = static_cast<int>(runs.size());
    n.count += static_cast<int>(runs.size());
    if (runs.empty()) continue;
    ++present;
    std::vector<double> mean(kinds, 0.0);
    for (const RunResult* x : runs)
      for (size_t k = 0; k < kinds; ++k) mean[k] += x->summaries[k] / runs.size();
    for (size_t k = 0; k < kinds; ++k) n.replicate_mean[b * kinds + k] = mean[k];
    for (const RunResult* x : runs)
      for (size_t i = 0; i < kinds; ++i)
        for (size_t j = 0; j < kinds; ++j) pooled(i, j) += (x->summaries[i] - mean[i]) * (x->summaries[j] - mean[j]);
  }
  n.sample_dof = n.count - present;
  if (n.sample_dof < kinds + 2)
    throw std::runtime_error(fmt::format("the packing noise cannot be measured: {} of {} replicate runs succeeded over {} targets, "
                                         "{} degrees of freedom where {} are needed",
                                         n.count, replicates.size(), present, n.sample_dof, kinds + 2));
  pooled /= n.sample_dof;
  n.sample = Eigen::MatrixXd::Zero(p, p);
  for (size_t b = 0; b < blocks; ++b) n.sample.block(b * kinds, b * kinds, kinds, kinds) = pooled;
  check_noise_diagonal(pr, n.sample);
  const double inflation = n.sample_dof / (n.sample_dof - kinds - 1.0);
  n.inflation.assign(p, inflation);
  n.dof.assign(p, 0.0);
  n.scale = n.sample * inflation;
  for (size_t b = 0; b < blocks; ++b) {
    std::vector<size_t> idx;
    for (size_t k = 0; k < kinds; ++k) idx.push_back(b * kinds + k);
    n.blocks.push_back(std::move(idx));
    n.block_dof.push_back(0.0);
  }
  return n;
}

Noise measure_noise(const BayesProblem& pr, const std::vector<DesignPoint>& replicates, BayesOptions::NoiseModel model) {
  const size_t p = pr.observed.size();
  std::vector<const RunResult*> ok;
  for (const DesignPoint& d : replicates)
    if (usable(d.result)) ok.push_back(&d.result);
  std::map<int, int> block_size;
  for (int b : pr.summary_block) block_size[b] += 1;
  int largest = 0;
  for (auto& [b, n] : block_size) largest = std::max(largest, n);
  const int r = static_cast<int>(ok.size());
  if (r < largest + 3)
    throw std::runtime_error(fmt::format("the packing noise cannot be measured: {} of {} replicate runs succeeded, {} are needed",
                                         r, replicates.size(), largest + 3));
  Noise n;
  n.count = r;
  n.sample_dof = r - 1;
  n.replicate_mean.assign(p, 0.0);
  for (const RunResult* x : ok)
    for (size_t j = 0; j < p; ++j) n.replicate_mean[j] += x->summaries[j] / r;
  n.sample = Eigen::MatrixXd::Zero(p, p);
  for (size_t i = 0; i < p; ++i)
    for (size_t j = 0; j < p; ++j) {
      if (pr.summary_block[i] != pr.summary_block[j]) continue;
      double s = 0;
      for (const RunResult* x : ok) s += (x->summaries[i] - n.replicate_mean[i]) * (x->summaries[j] - n.replicate_mean[j]);
      n.sample(i, j) = s / (r - 1);
    }
  check_noise_diagonal(pr, n.sample);
  const bool student = model == BayesOptions::NoiseModel::student_t;
  n.inflation.resize(p), n.dof.resize(p);
  n.scale = n.sample;
  for (size_t i = 0; i < p; ++i) {
    const int pb = block_size[pr.summary_block[i]];
    n.inflation[i] = student ? (r - 1.0) / (r - pb) : (r - 1.0) / (r - pb - 2.0);
    n.dof[i] = student ? r - pb : 0.0;
  }
  for (size_t i = 0; i < p; ++i)
    for (size_t j = 0; j < p; ++j) n.scale(i, j) *= n.inflation[i];  // equal within a block
  for (auto& [b, count] : block_size) {
    std::vector<size_t> idx;
    for (size_t i = 0; i < p; ++i)
      if (pr.summary_block[i] == b) idx.push_back(i);
    n.block_dof.push_back(n.dof[idx.front()]);
    n.blocks.push_back(std::move(idx));
  }
  return n;
}

// With control inputs: one emulator per summary kind over (u, x_b), each run at its block's
// conditions; each block's replicates enter as their mean at the box's centre.
std::vector<GaussianProcess> fit_condition_emulators(const BayesProblem& pr, const std::vector<DesignPoint>& design,
                                                     const Noise& noise) {
  const size_t blocks = pr.block_conditions.size(), kinds = pr.observed.size() / blocks;
  std::vector<std::vector<double>> x;
  std::vector<std::vector<double>> y(kinds), nugget(kinds);
  for (const DesignPoint& d : design)
    if (d.request.round != "replicate" && usable(d.result)) {
      const size_t b = static_cast<size_t>(d.request.block);
      x.push_back(with_conditions(d.request.unit, pr.block_conditions[b]));
      for (size_t k = 0; k < kinds; ++k) y[k].push_back(d.result.summaries[k]), nugget[k].push_back(noise.sample(b * kinds + k, b * kinds + k));
    }
  for (size_t b = 0; b < blocks; ++b) {
    if (noise.block_count[b] == 0) continue;
    x.push_back(with_conditions(std::vector<double>(pr.dimension, 0.5), pr.block_conditions[b]));
    for (size_t k = 0; k < kinds; ++k) {
      const size_t j = b * kinds + k;
      y[k].push_back(noise.replicate_mean[j]), nugget[k].push_back(noise.sample(j, j) / noise.block_count[b]);
    }
  }
  std::vector<GaussianProcess> gps;
  for (size_t k = 0; k < kinds; ++k) gps.push_back(GaussianProcess::fit(x, y[k], nugget[k]));
  return gps;
}

std::vector<GaussianProcess> fit_emulators(const BayesProblem& pr, const std::vector<DesignPoint>& design, const Noise& noise) {
  if (pr.has_conditions()) return fit_condition_emulators(pr, design, noise);
  const size_t p = pr.observed.size();
  std::vector<std::vector<double>> x;
  std::vector<std::vector<double>> y(p);
  std::vector<std::vector<double>> nugget(p);
  for (const DesignPoint& d : design)
    if (d.request.round != "replicate" && usable(d.result)) {
      x.push_back(d.request.unit);
      for (size_t j = 0; j < p; ++j) y[j].push_back(d.result.summaries[j]), nugget[j].push_back(noise.sample(j, j));
    }
  // The replicates enter as their mean, with the noise of a mean.
  x.push_back(std::vector<double>(pr.dimension, 0.5));
  for (size_t j = 0; j < p; ++j) y[j].push_back(noise.replicate_mean[j]), nugget[j].push_back(noise.sample(j, j) / noise.count);
  std::vector<GaussianProcess> gps;
  for (size_t j = 0; j < p; ++j) gps.push_back(GaussianProcess::fit(x, y[j], nugget[j]));
  return gps;
}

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

struct Posterior {
  ChainResult chains;
  std::vector<double> map;
  Eigen::MatrixXd laplace;
};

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

std::vector<double> pooled(const ChainResult& c, size_t j) {
  std::vector<double> v;
  for (const auto& chain : c.chains)
    for (const auto& p : chain) v.push_back(p[j]);
  return v;
}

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

// Distance in units of the posterior's 90 % width per parameter (at least 0.02 and at most 0.2 of
// the box), so that a batch spreads over the posterior however narrow it is, and a wide posterior
// still finds room between the initial design's points.
double distance(const std::vector<double>& a, const std::vector<double>& b, const std::vector<double>& width) {
  double s = 0;
  for (size_t j = 0; j < a.size(); ++j) s += (a[j] - b[j]) * (a[j] - b[j]) / (width[j] * width[j]);
  return std::sqrt(s);
}

constexpr double kExclusionRadius = 0.25;  // of the posterior's 90 % widths

struct Pick {
  std::vector<double> unit;
  int block = -1;
};

// With control inputs a candidate draw goes to the block whose summaries the emulator is least sure
// of there, and keeps its distance only from that block's runs.
std::vector<Pick> next_batch(const EmulatedLikelihood& like, const ChainResult& c, const std::vector<DesignPoint>& design, int batch) {
  std::vector<double> width;
  const std::vector<double> q = quantiles_of(c, c.chains[0][0].size());
  for (size_t j = 0; j < q.size() / 3; ++j) width.push_back(std::clamp(q[3 * j + 2] - q[3 * j], 0.02, 0.2));
  // Candidates: the draws, thinned to about a thousand.
  size_t total = 0;
  for (const auto& chain : c.chains) total += chain.size();
  const size_t stride = std::max<size_t>(1, total / 1000);
  struct Scored {
    double score;
    Pick pick;
  };
  std::vector<Scored> scored;
  double top = -INFINITY;
  for (const auto& l : c.log_density)
    for (double v : l) top = std::max(top, v);
  size_t k = 0;
  for (size_t ch = 0; ch < c.chains.size(); ++ch)
    for (size_t i = 0; i < c.chains[ch].size(); ++i, ++k)
      if (k % stride == 0) {
        const auto t = like.at(c.chains[ch][i]);
        double ratio = t.variance_ratio;
        int block = -1;
        for (size_t b = 0; b < t.block_variance_ratio.size(); ++b)
          if (block < 0 || t.block_variance_ratio[b] > ratio) ratio = t.block_variance_ratio[b], block = static_cast<int>(b);
        scored.push_back({std::exp(c.log_density[ch][i] - top) * ratio, {c.chains[ch][i], block}});
      }
  std::stable_sort(scored.begin(), scored.end(), [](const Scored& a, const Scored& b) { return a.score > b.score; });
  std::vector<Pick> chosen;
  for (const Scored& s : scored) {
    if (static_cast<int>(chosen.size()) == batch) break;
    const Pick& u = s.pick;
    bool far = true;
    for (const Pick& x : chosen)
      if (x.block == u.block) far = far && distance(x.unit, u.unit, width) >= kExclusionRadius;
    for (const DesignPoint& d : design)
      if (u.block < 0 || d.request.block == u.block) far = far && distance(d.request.unit, u.unit, width) >= kExclusionRadius;
    if (far) chosen.push_back(u);
  }
  return chosen;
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
}  // namespace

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
  const Noise noise = pr.has_conditions() ? measure_pooled_noise(pr, res.design) : measure_noise(pr, res.design, o.noise_model);
  res.replicates_ok = noise.count;
  res.inflation = noise.inflation;
  res.dof = noise.dof;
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
  std::vector<double> observed = pr.observed;
  if (o.mean_curve_offset && o.target_replicas > 1) {
    std::vector<DesignPoint> usable_replicates;
    for (size_t i = 0; i < static_cast<size_t>(o.replicates); ++i)
      if (usable(res.design[i].result)) usable_replicates.push_back(res.design[i]);
    res.mean_curve_offset = o.mean_curve_offset(usable_replicates);
    if (res.mean_curve_offset.size() != p) throw std::runtime_error("mean_curve_offset: one offset per summary expected");
    for (size_t j = 0; j < p; ++j) observed[j] -= res.mean_curve_offset[j];
  }
  Eigen::MatrixXd like_noise = noise.scale / o.target_replicas;
  std::vector<double> block_dof = noise.block_dof;
  if (o.ignore_noise) like_noise = Eigen::MatrixXd::Identity(p, p) * 1e-12, block_dof.assign(block_dof.size(), 0.0);
  std::vector<double> nugget(p);
  for (size_t j = 0; j < p; ++j) nugget[j] = noise.sample(j, j);

  Posterior post;
  for (int round = 0;; ++round) {
    res.likelihood =
        EmulatedLikelihood(fit_emulators(pr, res.design, noise), like_noise, noise.blocks, block_dof, nugget, observed, pr.block_conditions);
    res.likelihood.set_emulator_variance(o.emulator_variance_in_likelihood);
    post = sample_posterior(res.likelihood, res.design, d, o.chains, o.seed * 7919 + round);
    res.quantile_history.push_back(quantiles_of(post.chains, d));
    double max_ratio = 0;
    for (const auto& u : hpd_draws(post.chains, 0.9)) {
      const auto t = res.likelihood.at(u);
      for (size_t j = 0; j < p; ++j) max_ratio = std::max(max_ratio, t.variance[j] / nugget[j]);
    }
    res.max_variance_ratio_hpd = max_ratio;
    std::string q;
    for (size_t j = 0; j < d; ++j)
      q += fmt::format(" u{}: {:.3f} [{:.3f}, {:.3f}]", j, res.quantile_history.back()[3 * j + 1], res.quantile_history.back()[3 * j],
                       res.quantile_history.back()[3 * j + 2]);
    say(fmt::format("fit {} ({} runs): posterior median [90 %]{}; emulator variance / noise over the 90 % HPD at most {:.2f}", round,
                    res.runs, q, max_ratio));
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
