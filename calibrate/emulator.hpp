#pragma once
// A Gaussian-process emulator of one scalar summary over the normalised box [0, 1]^d, with a known
// per-point noise variance (the replicas' spread) as its nugget (BAYES.md 4.3).
// OpenTURNS' KrigingAlgorithm fits it (Matérn 5/2 kernel, linear trend, scales by maximum
// likelihood, KrigingAlgorithm::setNoise for the nugget); prediction is then the kriging formulas
// evaluated here with Eigen on OpenTURNS' fitted hyperparameters, because an MCMC chain asks for
// mean and variance point by point and OpenTURNS' per-point calls cost about 17 us against about
// 1 us here (docs/validation/calibration-coverage.md). tests/test_bayes.cpp checks the two agree.
#include <vector>

#include <Eigen/Dense>

namespace demcal {

struct GaussianProcessFit {
  std::vector<double> scales;   // Matérn length scales per input, in the unit box
  double amplitude = 0;         // sigma of the kernel, in units of the normalised output
  double output_mean = 0, output_sd = 1;  // the output is normalised before fitting
};

class GaussianProcess {
 public:
  // x: n points in [0, 1]^d; y: their values; noise_variance: per point (> 0), in y's units.
  // Throws std::invalid_argument on sizes that do not match or fewer than d + 2 points.
  static GaussianProcess fit(const std::vector<std::vector<double>>& x, const std::vector<double>& y,
                             const std::vector<double>& noise_variance);
  // The same with hyperparameters fixed (scales, amplitude as given; no trend when trend is false).
  static GaussianProcess with_hyperparameters(const std::vector<std::vector<double>>& x, const std::vector<double>& y,
                                              const std::vector<double>& noise_variance, const GaussianProcessFit& fit,
                                              bool trend);

  // Posterior mean and variance of the latent (noise-free) summary at u, in y's units.
  void predict(const double* u, double& mean, double& variance) const;
  // The same, and the kriging weights w (one per data point): the mean is linear in the data,
  // mean = output_mean + sum_r w_r (y_r - output_mean), so w says how each point's noise enters it.
  void predict(const double* u, double& mean, double& variance, Eigen::VectorXd& weights) const;
  double mean(const double* u) const;
  // The same at several points jointly: the means and the full covariance of the latent summary
  // there (what the emulator's error shares between points close to each other).
  void predict_joint(const std::vector<std::vector<double>>& points, Eigen::VectorXd& mean, Eigen::MatrixXd& covariance) const;
  // The same, and the kriging weights: column a holds the weights of the mean at points[a].
  void predict_joint(const std::vector<std::vector<double>>& points, Eigen::VectorXd& mean, Eigen::MatrixXd& covariance,
                     Eigen::MatrixXd& weights) const;
  // Leave-one-out standardised residuals of the noisy observations (each point predicted from the
  // others, noise included), hyperparameters and trend held fixed.
  std::vector<double> leave_one_out_z() const;

  const GaussianProcessFit& hyperparameters() const { return fit_; }
  // What rebuilds this emulator: with_hyperparameters on these gives the same predictions, bit for bit.
  std::vector<std::vector<double>> inputs() const;
  const std::vector<double>& outputs() const { return outputs_; }
  const std::vector<double>& noise_variances() const { return noise_variances_; }
  bool has_trend() const { return trend_; }
  size_t dimension() const { return static_cast<size_t>(x_.cols()); }
  size_t points() const { return static_cast<size_t>(x_.rows()); }

 private:
  double kernel(const double* a, const double* b) const;  // normalised output units
  void predict_at(const double* u, double& mean, double& variance, Eigen::VectorXd* weights) const;
  void predict_joint_at(const std::vector<std::vector<double>>& points, Eigen::VectorXd& mean, Eigen::MatrixXd& covariance,
                        Eigen::MatrixXd* weights) const;
  void factorise(const std::vector<double>& noise_variance, bool trend, const Eigen::VectorXd& beta);

  GaussianProcessFit fit_;
  Eigen::MatrixXd x_;          // n x d, row-major use
  std::vector<double> rows_;   // x_ row by row, contiguous
  Eigen::VectorXd y_;          // normalised
  std::vector<double> outputs_, noise_variances_;  // as given, y's units
  bool trend_ = true;
  Eigen::VectorXd beta_;       // trend coefficients (1, u_1, ..., u_d), normalised output
  Eigen::LLT<Eigen::MatrixXd> llt_;
  Eigen::VectorXd alpha_;      // C^-1 (y - F beta)
  Eigen::MatrixXd f_;          // n x (d + 1) trend basis at the data
  Eigen::LLT<Eigen::MatrixXd> trend_llt_;  // of F^T C^-1 F (universal kriging)
  Eigen::MatrixXd cinv_f_;     // C^-1 F
};

}  // namespace demcal
