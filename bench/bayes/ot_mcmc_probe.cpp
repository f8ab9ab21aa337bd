// Probe: does OpenTURNS 1.20's RandomWalkMetropolisHastings, on a log-posterior given as
// a function (as demcal's emulator likelihood will be), sample the analytic posterior of a Gaussian
// linear model? y_i = a + b t_i + e_i, sigma = 0.1 known, priors N(0, 10^2): the posterior is
// Gaussian with precision X^T X / sigma^2 + I / 100. Compares means and sds (20,000 draws after a
// burn-in of 2,000). Build and run: bench/bayes/run_probe.sh.
#include <Eigen/Dense>
#include <openturns/OT.hxx>

#include <cmath>
#include <cstdio>
#include <string>

int main() {
  const int n = 10;
  const double sigma = 0.1;
  const double e[n] = {0.05, -0.12, 0.08, 0.01, -0.03, 0.11, -0.07, 0.02, -0.09, 0.04};
  Eigen::MatrixXd X(n, 2);
  Eigen::VectorXd y(n);
  std::string sum;
  for (int i = 0; i < n; ++i) {
    const double t = i / 9.0;
    X(i, 0) = 1, X(i, 1) = t, y(i) = 1 + 2 * t + e[i];
    sum += (i ? "+" : "") + ("(" + std::to_string(y(i)) + "-a-b*" + std::to_string(t) + ")^2");
  }
  const Eigen::MatrixXd precision = X.transpose() * X / (sigma * sigma) + Eigen::MatrixXd::Identity(2, 2) / 100.0;
  const Eigen::MatrixXd cov = precision.inverse();
  const Eigen::VectorXd mean = cov * X.transpose() * y / (sigma * sigma);

  const OT::SymbolicFunction log_posterior(OT::Description({"a", "b"}),
                                           OT::Description(1, "-0.5*(" + sum + ")/" + std::to_string(sigma * sigma) + "-0.5*(a^2+b^2)/100"));
  OT::RandomGenerator::SetSeed(7);
  OT::Normal proposal(OT::Point(2, 0.0), OT::Point(2, 0.05), OT::CorrelationMatrix(2));
  OT::RandomWalkMetropolisHastings sampler(log_posterior, OT::Interval(OT::Point(2, -100.0), OT::Point(2, 100.0)),
                                           OT::Point({1.0, 2.0}), proposal);
  sampler.setBurnIn(2000);
  const OT::Sample draws = sampler.getSample(20000);
  const OT::Point m = draws.computeMean(), sd = draws.computeStandardDeviation();
  std::printf("acceptance rate %.3f\n", sampler.getAcceptanceRate());
  double worst = 0;
  for (int k = 0; k < 2; ++k) {
    const double s = std::sqrt(cov(k, k));
    std::printf("%c: mean %.5f (analytic %.5f), sd %.5f (analytic %.5f)\n", "ab"[k], m[k], mean(k), sd[k], s);
    worst = std::max({worst, std::abs(m[k] - mean(k)) / s, std::abs(sd[k] - s) / s});
  }
  std::printf("largest difference: %.3f posterior sds\n", worst);
  return worst < 0.1 ? 0 : 1;
}
