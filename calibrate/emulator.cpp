#include "emulator.hpp"

#include <openturns/OT.hxx>

#include "openturns_setup.hpp"

#include <cmath>
#include <stdexcept>

namespace demcal {

namespace {
Eigen::MatrixXd to_matrix(const std::vector<std::vector<double>>& x) {
  if (x.empty()) throw std::invalid_argument("emulator: no design points");
  const size_t d = x.front().size();
  Eigen::MatrixXd m(x.size(), d);
  for (size_t i = 0; i < x.size(); ++i) {
    if (x[i].size() != d) throw std::invalid_argument("emulator: design points of different dimensions");
    for (size_t j = 0; j < d; ++j) m(i, j) = x[i][j];
  }
  return m;
}

void check_sizes(const std::vector<std::vector<double>>& x, const std::vector<double>& y, const std::vector<double>& noise) {
  if (x.size() != y.size() || x.size() != noise.size())
    throw std::invalid_argument("emulator: points, values and noise variances differ in number");
  if (x.empty() || x.size() < x.front().size() + 2)
    throw std::invalid_argument("emulator: " + std::to_string(x.size()) + " points cannot fit a trend in " +
                                std::to_string(x.empty() ? 0 : x.front().size()) + " dimensions");
  for (double v : noise)
    if (!(v > 0) || !std::isfinite(v)) throw std::invalid_argument("emulator: noise variances must be positive");
  for (double v : y)
    if (!std::isfinite(v)) throw std::invalid_argument("emulator: a value is not finite");
}
}  // namespace

GaussianProcess GaussianProcess::fit(const std::vector<std::vector<double>>& x, const std::vector<double>& y,
                                     const std::vector<double>& noise_variance) {
  use_openturns_deterministically();
  check_sizes(x, y, noise_variance);
  const size_t n = x.size(), d = x.front().size();
  GaussianProcessFit hp;
  double mean = 0, var = 0;
  for (double v : y) mean += v / n;
  for (double v : y) var += (v - mean) * (v - mean) / (n - 1);
  hp.output_mean = mean;
  hp.output_sd = var > 0 ? std::sqrt(var) : 1.0;

  OT::Sample in(n, d), out(n, 1);
  OT::Point noise(n);
  for (size_t i = 0; i < n; ++i) {
    for (size_t j = 0; j < d; ++j) in(i, j) = x[i][j];
    out(i, 0) = (y[i] - mean) / hp.output_sd;
    noise[i] = noise_variance[i] / (hp.output_sd * hp.output_sd);
  }
  OT::MaternModel kernel(OT::Point(d, 0.3), OT::Point(1, 1.0), 2.5);
  OT::KrigingAlgorithm algo(in, out, kernel, OT::LinearBasisFactory(d).build());
  algo.setNoise(noise);
  // Scales between a thirtieth of the box (finer would fit the packing noise) and three boxes
  // (a nearly linear summary); with a noise given, the amplitude is optimised too.
  const size_t optimised = algo.getReducedLogLikelihoodFunction().getInputDimension();
  OT::Point lower(optimised, 0.03), upper(optimised, 3.0);
  for (size_t k = d; k < optimised; ++k) lower[k] = 1e-2, upper[k] = 1e2;
  algo.setOptimizationBounds(OT::Interval(lower, upper));
  algo.run();
  const OT::KrigingResult result = algo.getResult();
  const OT::CovarianceModel model = result.getCovarianceModel();
  for (size_t j = 0; j < d; ++j) hp.scales.push_back(model.getScale()[j]);
  hp.amplitude = model.getAmplitude()[0];

  GaussianProcess gp;
  gp.fit_ = hp;
  gp.x_ = to_matrix(x);
  gp.y_.resize(n);
  for (size_t i = 0; i < n; ++i) gp.y_(i) = out(i, 0);
  gp.outputs_ = y, gp.noise_variances_ = noise_variance;
  gp.trend_ = true;
  // The trend by generalised least squares on the fitted kernel (what OpenTURNS computes for fixed
  // hyperparameters; its coefficients after the optimisation can lag the final kernel slightly).
  gp.factorise(noise_variance, true, Eigen::VectorXd());
  return gp;
}

GaussianProcess GaussianProcess::with_hyperparameters(const std::vector<std::vector<double>>& x, const std::vector<double>& y,
                                                      const std::vector<double>& noise_variance,
                                                      const GaussianProcessFit& fit, bool trend) {
  check_sizes(x, y, noise_variance);
  GaussianProcess gp;
  gp.fit_ = fit;
  gp.x_ = to_matrix(x);
  gp.y_.resize(x.size());
  for (size_t i = 0; i < x.size(); ++i) gp.y_(i) = (y[i] - fit.output_mean) / fit.output_sd;
  gp.outputs_ = y, gp.noise_variances_ = noise_variance;
  gp.trend_ = trend;
  // With a trend and fixed hyperparameters, beta is the generalised least-squares estimate.
  gp.factorise(noise_variance, trend, Eigen::VectorXd());
  return gp;
}

std::vector<std::vector<double>> GaussianProcess::inputs() const {
  std::vector<std::vector<double>> x(static_cast<size_t>(x_.rows()), std::vector<double>(static_cast<size_t>(x_.cols())));
  for (Eigen::Index i = 0; i < x_.rows(); ++i)
    for (Eigen::Index j = 0; j < x_.cols(); ++j) x[i][j] = x_(i, j);
  return x;
}

double GaussianProcess::kernel(const double* a, const double* b) const {
  double r2 = 0;
  for (Eigen::Index j = 0; j < x_.cols(); ++j) {
    const double t = (a[j] - b[j]) / fit_.scales[j];
    r2 += t * t;
  }
  const double s5r = std::sqrt(5.0 * r2);
  return fit_.amplitude * fit_.amplitude * (1 + s5r + 5.0 * r2 / 3.0) * std::exp(-s5r);
}

void GaussianProcess::factorise(const std::vector<double>& noise_variance, bool trend, const Eigen::VectorXd& beta) {
  const Eigen::Index n = x_.rows(), d = x_.cols();
  const Eigen::MatrixXd xr = x_;  // rows contiguous below
  Eigen::MatrixXd c(n, n);
  std::vector<double> a(d), b(d);
  for (Eigen::Index i = 0; i < n; ++i)
    for (Eigen::Index k = 0; k <= i; ++k) {
      for (Eigen::Index j = 0; j < d; ++j) a[j] = xr(i, j), b[j] = xr(k, j);
      c(i, k) = c(k, i) = kernel(a.data(), b.data());
    }
  const double sd2 = fit_.output_sd * fit_.output_sd;
  for (Eigen::Index i = 0; i < n; ++i) c(i, i) += noise_variance[i] / sd2;
  llt_.compute(c);
  if (llt_.info() != Eigen::Success) throw std::runtime_error("emulator: the covariance matrix is not positive definite");
  rows_.resize(static_cast<size_t>(n * d));
  for (Eigen::Index i = 0; i < n; ++i)
    for (Eigen::Index j = 0; j < d; ++j) rows_[static_cast<size_t>(i * d + j)] = xr(i, j);
  if (trend) {
    f_.resize(n, d + 1);
    for (Eigen::Index i = 0; i < n; ++i) {
      f_(i, 0) = 1;
      for (Eigen::Index j = 0; j < d; ++j) f_(i, j + 1) = xr(i, j);
    }
    cinv_f_ = llt_.solve(f_);
    trend_llt_.compute(f_.transpose() * cinv_f_);
    beta_ = beta.size() == d + 1 ? beta : Eigen::VectorXd(trend_llt_.solve(cinv_f_.transpose() * y_));
    alpha_ = llt_.solve(y_ - f_ * beta_);
  } else {
    beta_.resize(0);
    alpha_ = llt_.solve(y_);
  }
}

void GaussianProcess::predict(const double* u, double& mean, double& variance) const { predict_at(u, mean, variance, nullptr); }

void GaussianProcess::predict(const double* u, double& mean, double& variance, Eigen::VectorXd& weights) const {
  predict_at(u, mean, variance, &weights);
}

void GaussianProcess::predict_at(const double* u, double& mean, double& variance, Eigen::VectorXd* weights) const {
  const Eigen::Index n = x_.rows(), d = x_.cols();
  Eigen::VectorXd k(n);
  std::vector<double> row(d);
  for (Eigen::Index i = 0; i < n; ++i) {
    for (Eigen::Index j = 0; j < d; ++j) row[j] = x_(i, j);
    k(i) = kernel(u, row.data());
  }
  double m = k.dot(alpha_);
  const Eigen::VectorXd cinv_k = llt_.solve(k);
  double v = kernel(u, u) - k.dot(cinv_k);
  if (trend_) {
    Eigen::VectorXd f(d + 1);
    f(0) = 1;
    for (Eigen::Index j = 0; j < d; ++j) f(j + 1) = u[j];
    m += f.dot(beta_);
    // The trend is estimated from the same data: its uncertainty adds to the variance.
    const Eigen::VectorXd r = f - cinv_f_.transpose() * k;
    const Eigen::VectorXd trend_weights = trend_llt_.solve(r);
    v += r.dot(trend_weights);
    if (weights) *weights = cinv_k + cinv_f_ * trend_weights;
  } else if (weights) {
    *weights = cinv_k;
  }
  mean = fit_.output_mean + fit_.output_sd * m;
  variance = std::max(0.0, v) * fit_.output_sd * fit_.output_sd;
}

void GaussianProcess::predict_joint(const std::vector<std::vector<double>>& points, Eigen::VectorXd& mean,
                                    Eigen::MatrixXd& covariance) const {
  predict_joint_at(points, mean, covariance, nullptr);
}

void GaussianProcess::predict_joint(const std::vector<std::vector<double>>& points, Eigen::VectorXd& mean,
                                    Eigen::MatrixXd& covariance, Eigen::MatrixXd& weights) const {
  predict_joint_at(points, mean, covariance, &weights);
}

void GaussianProcess::predict_joint_at(const std::vector<std::vector<double>>& points, Eigen::VectorXd& mean,
                                       Eigen::MatrixXd& covariance, Eigen::MatrixXd* weights) const {
  const Eigen::Index n = x_.rows(), d = x_.cols(), m = static_cast<Eigen::Index>(points.size());
  Eigen::MatrixXd k(n, m);
  for (Eigen::Index i = 0; i < n; ++i)
    for (Eigen::Index a = 0; a < m; ++a) k(i, a) = kernel(points[a].data(), &rows_[static_cast<size_t>(i * d)]);
  // A few points against the design: coefficient-wise products beat the blocked ones at this size.
  mean = k.transpose().lazyProduct(alpha_);
  const Eigen::MatrixXd w = llt_.matrixL().solve(k);  // k^T C^-1 k = w^T w, one triangular solve
  covariance.resize(m, m);
  for (Eigen::Index a = 0; a < m; ++a)
    for (Eigen::Index b = 0; b <= a; ++b) covariance(a, b) = covariance(b, a) = kernel(points[a].data(), points[b].data());
  covariance -= w.transpose().lazyProduct(w);
  if (weights) *weights = llt_.matrixU().solve(w);  // C^-1 k
  if (trend_) {
    Eigen::MatrixXd f(d + 1, m);
    for (Eigen::Index a = 0; a < m; ++a) {
      f(0, a) = 1;
      for (Eigen::Index j = 0; j < d; ++j) f(j + 1, a) = points[a][j];
    }
    mean += f.transpose().lazyProduct(beta_);
    const Eigen::MatrixXd r = f - cinv_f_.transpose().lazyProduct(k);
    const Eigen::MatrixXd trend_weights = trend_llt_.solve(r);
    covariance += r.transpose().lazyProduct(trend_weights);
    if (weights) *weights += cinv_f_ * trend_weights;
  }
  const Eigen::MatrixXd products = covariance;  // symmetric up to the products' rounding: made exactly so
  covariance = 0.5 * (products + products.transpose());
  const double sd = fit_.output_sd;
  for (Eigen::Index a = 0; a < m; ++a) {
    mean(a) = fit_.output_mean + sd * mean(a);
    covariance(a, a) = std::max(0.0, covariance(a, a));
  }
  covariance *= sd * sd;
}

double GaussianProcess::mean(const double* u) const {
  double m = 0, v = 0;
  predict(u, m, v);
  return m;
}

std::vector<double> GaussianProcess::leave_one_out_z() const {
  // For a GP with fixed hyperparameters the leave-one-out residual of point i is [C^-1 r]_i / [C^-1]_ii
  // with variance 1 / [C^-1]_ii (r the data less the trend).
  const Eigen::Index n = x_.rows();
  const Eigen::MatrixXd cinv = llt_.solve(Eigen::MatrixXd::Identity(n, n));
  std::vector<double> z(n);
  for (Eigen::Index i = 0; i < n; ++i) z[i] = alpha_(i) / std::sqrt(cinv(i, i));
  return z;
}

}  // namespace demcal
