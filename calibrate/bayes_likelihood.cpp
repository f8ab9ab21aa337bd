// The emulated likelihood: one normal (or Student t) per block of summaries, or with control inputs
// one normal over all blocks with the emulators' joint covariance.
#include "bayes_parts.hpp"

#include <gsl/gsl_cdf.h>
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <stdexcept>

#include "vec3.hpp"

namespace demcal {

EmulatedLikelihood::EmulatedLikelihood(std::vector<GaussianProcess> emulators, Eigen::MatrixXd noise,
                                       std::vector<std::vector<size_t>> blocks, std::vector<double> dof,
                                       std::vector<double> nugget, std::vector<double> observed,
                                       std::vector<std::vector<double>> block_conditions, NoiseShape noise_shape)
    : emulators_(std::move(emulators)), noise_(std::move(noise)), blocks_(std::move(blocks)), dof_(std::move(dof)),
      nugget_(std::move(nugget)), observed_(std::move(observed)), conditions_(std::move(block_conditions)),
      noise_shape_(std::move(noise_shape)) {
  // Every emulator is fitted on the same runs, in the same order (fit_emulators), so run r's noise
  // is shared by summaries i and j with the noise covariance's correlation.
  const size_t kinds = emulators_.size();
  for (size_t i = 0; i < kinds; ++i)
    for (size_t j = i + 1; j < kinds; ++j) {
      const double rho = noise_(i, j) / std::sqrt(noise_(i, i) * noise_(j, j));
      if (!(std::abs(rho) > 0)) continue;
      const std::vector<double>& a = emulators_[i].noise_variances();
      const std::vector<double>& b = emulators_[j].noise_variances();
      if (a.size() != b.size()) throw std::logic_error("emulators fitted on different runs cannot share their noise");
      SharedNoise s{i, j, Eigen::VectorXd(static_cast<Eigen::Index>(a.size()))};
      for (size_t r = 0; r < a.size(); ++r) s.per_run(static_cast<Eigen::Index>(r)) = rho * std::sqrt(a[r] * b[r]);
      shared_noise_.push_back(std::move(s));
    }
}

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
}  // namespace

namespace bayes_parts {

std::vector<double> with_conditions(const std::vector<double>& u, const std::vector<double>& x) {
  std::vector<double> z = u;
  z.insert(z.end(), x.begin(), x.end());
  return z;
}

bool usable(const RunResult& r) {
  if (!r.ok) return false;
  for (double v : r.summaries)
    if (!std::isfinite(v)) return false;
  return true;
}

bool is_replicate(const RunRequest& r) { return r.round == "replicate" || r.round == kPosteriorReplicateRound; }

}  // namespace bayes_parts

using bayes_parts::with_conditions;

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
  const bool shared = emulator_variance_ && !shared_noise_.empty();  // the weights cost a vector per kind
  std::vector<Eigen::MatrixXd> weights(shared ? kinds : 0);
  for (size_t k = 0; k < kinds; ++k) {
    if (shared)
      emulators_[k].predict_joint(points, m, v, weights[k]);
    else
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
  if (shared)
    for (const SharedNoise& s : shared_noise_) {
      const Eigen::MatrixXd between = weights[s.i].transpose() * s.per_run.asDiagonal() * weights[s.j];  // blocks x blocks
      for (size_t b = 0; b < blocks; ++b)
        for (size_t b2 = 0; b2 < blocks; ++b2) {
          c(b * kinds + s.i, b2 * kinds + s.j) += between(b, b2);
          c(b2 * kinds + s.j, b * kinds + s.i) += between(b, b2);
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
  const double factor = noise_shape_.factor(u);
  Eigen::MatrixXd c = noise_ * factor;
  Eigen::VectorXd r(p);
  const bool shared = emulator_variance_ && !shared_noise_.empty();  // the weights cost a vector per summary
  std::vector<Eigen::VectorXd> weights(shared ? p : 0);
  for (size_t j = 0; j < p; ++j) {
    if (shared)
      emulators_[j].predict(u.data(), t.mean[j], t.variance[j], weights[j]);
    else
      emulators_[j].predict(u.data(), t.mean[j], t.variance[j]);
    if (emulator_variance_) c(j, j) += t.variance[j];
    r(j) = observed_[j] - t.mean[j];
    t.variance_ratio += t.variance[j] / (nugget_[j] * factor);
  }
  if (shared)
    for (const SharedNoise& s : shared_noise_) {
      const double between = weights[s.i].dot(s.per_run.cwiseProduct(weights[s.j]));
      c(s.i, s.j) += between, c(s.j, s.i) += between;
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

}  // namespace demcal
