// Probe: does OpenTURNS 1.20's KrigingAlgorithm with per-point noise (setNoise) give
// the textbook noisy-GP posterior? A zero-mean GP with a squared-exponential kernel of fixed
// hyperparameters, 8 noisy observations of sin(6x) with per-point noise variances, compared at 5
// points with the posterior computed by hand (Eigen):
//   mean = k*^T (K + N)^-1 y,  var = k** - k*^T (K + N)^-1 k*.
// Build and run: bench/bayes/run_probe.sh. Prints the largest relative differences.
#include <Eigen/Dense>
#include <openturns/OT.hxx>

#include <cmath>
#include <cstdio>

int main() {
  const int n = 8;
  const double scale = 0.2, amplitude = 1.0;
  std::vector<double> x(n), y(n), noise_var(n);
  for (int i = 0; i < n; ++i) {
    x[i] = (i + 0.5) / n;
    noise_var[i] = std::pow(0.05 + 0.1 * x[i], 2);  // heteroscedastic, as replica noise is
    y[i] = std::sin(6 * x[i]) + ((i % 3) - 1) * 0.07;  // fixed "noise" so the run repeats
  }
  OT::Sample in(n, 1), out(n, 1);
  for (int i = 0; i < n; ++i) in(i, 0) = x[i], out(i, 0) = y[i];
  OT::SquaredExponential kernel(OT::Point(1, scale), OT::Point(1, amplitude));
  OT::KrigingAlgorithm algo(in, out, kernel, OT::Basis());  // empty basis: zero trend (simple kriging)
  algo.setOptimizeParameters(false);
  algo.setNoise(OT::Point(noise_var.begin(), noise_var.end()));
  algo.run();
  const OT::KrigingResult result = algo.getResult();

  auto k = [&](double a, double b) {  // OpenTURNS' SquaredExponential: sigma^2 exp(-(a-b)^2 / (2 theta^2))
    return amplitude * amplitude * std::exp(-0.5 * (a - b) * (a - b) / (scale * scale));
  };
  Eigen::MatrixXd K(n, n);
  Eigen::VectorXd Y(n);
  for (int i = 0; i < n; ++i) {
    Y(i) = y[i];
    for (int j = 0; j < n; ++j) K(i, j) = k(x[i], x[j]) + (i == j ? noise_var[i] : 0.0);
  }
  const Eigen::LLT<Eigen::MatrixXd> llt(K);
  double worst_mean = 0, worst_var = 0;
  for (double t : {0.03, 0.31, 0.5, 0.77, 0.99}) {
    Eigen::VectorXd ks(n);
    for (int i = 0; i < n; ++i) ks(i) = k(t, x[i]);
    const double mean = ks.dot(llt.solve(Y));
    const double var = k(t, t) - ks.dot(llt.solve(ks));
    const double ot_mean = result.getConditionalMean(OT::Point(1, t))[0];
    const double ot_var = result.getConditionalMarginalVariance(OT::Point(1, t));
    std::printf("x %.2f  mean %.10f (OT %.10f)  var %.10f (OT %.10f)\n", t, mean, ot_mean, var, ot_var);
    worst_mean = std::max(worst_mean, std::abs(ot_mean - mean) / std::max(1e-12, std::abs(mean)));
    worst_var = std::max(worst_var, std::abs(ot_var - var) / std::max(1e-12, var));
  }
  std::printf("largest relative difference: mean %.3g, variance %.3g\n", worst_mean, worst_var);
  return worst_mean < 1e-6 && worst_var < 1e-6 ? 0 : 1;
}
