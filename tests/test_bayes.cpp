// The Bayesian path's parts against known answers (BAYES.md 4.9): the noisy emulator against a
// hand-computed 1-D posterior and against OpenTURNS' own kriging prediction, MCMC against an
// analytic Gaussian posterior, R-hat against chains that disagree, Sobol indices on the Ishigami
// function, the maximin design's strata, the curve summaries.
#include <gtest/gtest.h>

#include <openturns/OT.hxx>

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <map>
#include <random>
#include <sstream>
#include <string>

#include "bayes.hpp"
#include "bayes_parts.hpp"
#include "emulator.hpp"
#include "mcmc.hpp"
#include "openturns_setup.hpp"
#include "prediction.hpp"
#include "sobol.hpp"
#include "summaries.hpp"
#include "vec3.hpp"

using namespace demcal;

TEST(Emulator, NoisyPosteriorMatchesTheHandComputedOne) {
  // Three points, zero trend, fixed Matérn 5/2 hyperparameters: mean = k^T (K + N)^-1 y and
  // var = k(x, x) - k^T (K + N)^-1 k, computed here with an explicit 3 x 3 inverse.
  const std::vector<std::vector<double>> x = {{0.1}, {0.5}, {0.8}};
  const std::vector<double> y = {1.0, 2.0, 0.5}, noise = {0.04, 0.01, 0.09};
  GaussianProcessFit hp;
  hp.scales = {0.3};
  hp.amplitude = 1.5;
  hp.output_mean = 0, hp.output_sd = 1;
  const GaussianProcess gp = GaussianProcess::with_hyperparameters(x, y, noise, hp, false);
  auto k = [&](double a, double b) {
    const double r = std::abs(a - b) / 0.3;
    return 2.25 * (1 + std::sqrt(5.0) * r + 5 * r * r / 3) * std::exp(-std::sqrt(5.0) * r);
  };
  Eigen::Matrix3d c;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) c(i, j) = k(x[i][0], x[j][0]) + (i == j ? noise[i] : 0);
  const Eigen::Matrix3d ci = c.inverse();
  for (double t : {0.0, 0.3, 0.5, 0.65, 1.0}) {
    Eigen::Vector3d ks(k(t, 0.1), k(t, 0.5), k(t, 0.8));
    const double mean = ks.dot(ci * Eigen::Vector3d(1.0, 2.0, 0.5)), var = k(t, t) - ks.dot(ci * ks);
    double m = 0, v = 0;
    gp.predict(&t, m, v);
    EXPECT_NEAR(m, mean, 1e-12 * std::max(1.0, std::abs(mean))) << t;
    EXPECT_NEAR(v, var, 1e-12 * std::max(1.0, var)) << t;
  }
}

TEST(Emulator, FittedPredictionsAgreeWithOpenTurnsKriging) {
  // The emulator fits with OpenTURNS and predicts with its own formulas: on the same
  // hyperparameters (linear trend, noise) both must give the same mean and variance.
  OT::Log::Show(OT::Log::NONE);
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u01(0, 1);
  std::normal_distribution<double> noise(0, 0.05);
  std::vector<std::vector<double>> x;
  std::vector<double> y, nv;
  for (int i = 0; i < 25; ++i) {
    const double a = u01(rng), b = u01(rng);
    x.push_back({a, b});
    y.push_back(std::log(1 + 3 * a) + 0.4 * b * b + noise(rng));
    nv.push_back(0.0025 * (1 + a));
  }
  const GaussianProcess gp = GaussianProcess::fit(x, y, nv);
  const GaussianProcessFit& hp = gp.hyperparameters();
  OT::Sample in(25, 2), out(25, 1);
  OT::Point n(25);
  for (int i = 0; i < 25; ++i)
    in(i, 0) = x[i][0], in(i, 1) = x[i][1], out(i, 0) = (y[i] - hp.output_mean) / hp.output_sd,
              n[i] = nv[i] / (hp.output_sd * hp.output_sd);
  OT::MaternModel kernel(OT::Point({hp.scales[0], hp.scales[1]}), OT::Point(1, hp.amplitude), 2.5);
  OT::KrigingAlgorithm algo(in, out, kernel, OT::LinearBasisFactory(2).build());
  algo.setNoise(n);
  algo.setOptimizeParameters(false);
  algo.run();
  const OT::KrigingResult r = algo.getResult();
  for (double a : {0.05, 0.4, 0.9})
    for (double b : {0.1, 0.7}) {
      const double pt[2] = {a, b};
      double m = 0, v = 0;
      gp.predict(pt, m, v);
      const double ot_m = hp.output_mean + hp.output_sd * r.getConditionalMean(OT::Point({a, b}))[0];
      const double ot_v = hp.output_sd * hp.output_sd * r.getConditionalMarginalVariance(OT::Point({a, b}));
      EXPECT_NEAR(m, ot_m, 1e-8 * std::max(1.0, std::abs(ot_m)));
      EXPECT_NEAR(v, ot_v, 1e-6 * ot_v + 1e-12);
    }
  // Jointly at several points: the same means and marginal variances, and the cross-covariance
  // OpenTURNS' conditional covariance gives (what the likelihood with control inputs uses).
  const std::vector<std::vector<double>> pts = {{0.05, 0.1}, {0.1, 0.15}, {0.4, 0.7}, {0.9, 0.7}};
  Eigen::VectorXd jm;
  Eigen::MatrixXd jc;
  gp.predict_joint(pts, jm, jc);
  OT::Sample at(4, 2);
  for (int i = 0; i < 4; ++i) at(i, 0) = pts[i][0], at(i, 1) = pts[i][1];
  const OT::CovarianceMatrix ot_c = r.getConditionalCovariance(at);
  for (int i = 0; i < 4; ++i) {
    double m = 0, v = 0;
    gp.predict(pts[i].data(), m, v);
    EXPECT_NEAR(jm(i), m, 1e-10 * std::max(1.0, std::abs(m)));
    EXPECT_NEAR(jc(i, i), v, 1e-9 * v + 1e-14);
    for (int k = 0; k < 4; ++k) {
      EXPECT_NEAR(jc(i, k), hp.output_sd * hp.output_sd * ot_c(i, k), 1e-6 * std::sqrt(jc(i, i) * jc(k, k)) + 1e-12) << i << " " << k;
      EXPECT_EQ(jc(i, k), jc(k, i));
    }
  }
  EXPECT_GT(jc(0, 1), 0.5 * std::sqrt(jc(0, 0) * jc(1, 1)));  // close points share most of their error
  // Leave-one-out residuals of a well-specified fit are mostly within 3.
  int outside = 0;
  for (double z : gp.leave_one_out_z()) outside += std::abs(z) > 3;
  EXPECT_LE(outside, 1);
}

TEST(Emulator, AFitDoesNotDependOnWhereTheHeapPutsItsBuffers) {
  // The same data must give the same hyperparameters bit for bit wherever the allocator puts the
  // buffers. Through ATLAS's BLAS (which Debian's Ceres used to link first) this fit's
  // hyperparameters took one of two values as the heap moved, so a calibration rerun on stored runs
  // gave another posterior. Most data sets do not show it; this one, from a real calibration, does.
  std::ifstream in(std::string(DEMCAL_SOURCE_DIR) + "/tests/data/kriging_alignment.txt");
  ASSERT_TRUE(in) << "tests/data/kriging_alignment.txt";
  std::vector<std::vector<double>> x;
  std::vector<double> y, nv;
  for (std::string line; std::getline(in, line);) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream fields(line);
    std::vector<double> v;
    for (std::string t; fields >> t;) v.push_back(std::strtod(t.c_str(), nullptr));
    ASSERT_EQ(v.size(), 5u) << line;
    x.push_back({v[0], v[1], v[2]}), y.push_back(v[3]), nv.push_back(v[4]);
  }
  ASSERT_EQ(x.size(), 51u);
  const GaussianProcessFit first = GaussianProcess::fit(x, y, nv).hyperparameters();
  std::vector<std::vector<char>> shifts;  // kept alive, so that each fit's buffers lie elsewhere
  for (size_t k = 0; k < 12; ++k) {
    shifts.emplace_back(8 * (k * 37 % 101 + 1));
    const GaussianProcessFit again = GaussianProcess::fit(x, y, nv).hyperparameters();
    ASSERT_EQ(again.amplitude, first.amplitude) << "fit " << k + 2 << "; BLAS from " << blas_library();
    for (size_t j = 0; j < 3; ++j) ASSERT_EQ(again.scales[j], first.scales[j]) << "fit " << k + 2 << "; BLAS from " << blas_library();
  }
}

TEST(Emulator, KrigingWeightsAreTheMeansDerivativeInTheData) {
  // The mean is linear in the data: raising y_r by delta moves it by w_r delta, at one point and
  // jointly, with and without the trend (whose estimate is itself linear in the data).
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u01(0, 1);
  std::vector<std::vector<double>> x;
  std::vector<double> y, nv;
  for (int i = 0; i < 12; ++i) {
    const double a = u01(rng), b = u01(rng);
    x.push_back({a, b}), y.push_back(std::sin(3 * a) + b), nv.push_back(0.01 * (1 + a));
  }
  GaussianProcessFit hp;
  hp.scales = {0.4, 0.7}, hp.amplitude = 1.2, hp.output_mean = 0.3, hp.output_sd = 0.8;
  const std::vector<std::vector<double>> at = {{0.2, 0.9}, {0.55, 0.4}, {1.0, 0.0}};
  for (bool trend : {false, true}) {
    const GaussianProcess gp = GaussianProcess::with_hyperparameters(x, y, nv, hp, trend);
    Eigen::VectorXd joint_mean;
    Eigen::MatrixXd joint_cov, joint_w;
    gp.predict_joint(at, joint_mean, joint_cov, joint_w);
    ASSERT_EQ(joint_w.rows(), 12);
    ASSERT_EQ(joint_w.cols(), 3);
    for (size_t a = 0; a < at.size(); ++a) {
      double m = 0, v = 0;
      Eigen::VectorXd w;
      gp.predict(at[a].data(), m, v, w);
      ASSERT_EQ(w.size(), 12);
      for (int r = 0; r < 12; ++r) {
        std::vector<double> y2 = y;
        y2[r] += 0.5;
        const GaussianProcess moved = GaussianProcess::with_hyperparameters(x, y2, nv, hp, trend);
        const double derivative = (moved.mean(at[a].data()) - m) / 0.5;
        EXPECT_NEAR(w(r), derivative, 1e-9) << "trend " << trend << " point " << a << " run " << r;
        EXPECT_NEAR(joint_w(r, static_cast<Eigen::Index>(a)), w(r), 1e-9);
      }
      if (trend) {
        EXPECT_NEAR(w.sum(), 1.0, 1e-9);  // the constant of the trend is reproduced
      }
    }
  }
}

TEST(Emulator, TwoSummariesWithCorrelatedNoiseErrTogether) {
  // Two emulators on the same runs, their noise correlated 0.9 per run: over many draws of the
  // noise, the covariance of their means at a point is what the likelihood adds between them,
  // rho * sum_r w1_r w2_r sqrt(N1_r N2_r), and the difference of the two emulators is then far
  // less uncertain than the sum of their variances says.
  std::vector<std::vector<double>> x;
  std::vector<double> n1, n2;
  for (int i = 0; i < 15; ++i) x.push_back({(i + 0.5) / 15.0}), n1.push_back(0.04), n2.push_back(0.01 * (1 + i % 3));
  GaussianProcessFit hp;
  hp.scales = {0.3}, hp.amplitude = 1.0, hp.output_mean = 0, hp.output_sd = 1;
  const double rho = 0.9, u = 0.37;
  std::vector<double> y0(15, 0.0);
  double m = 0, v = 0;
  Eigen::VectorXd w1, w2;
  GaussianProcess::with_hyperparameters(x, y0, n1, hp, true).predict(&u, m, v, w1);
  GaussianProcess::with_hyperparameters(x, y0, n2, hp, true).predict(&u, m, v, w2);
  double predicted = 0;
  for (int r = 0; r < 15; ++r) predicted += rho * w1(r) * w2(r) * std::sqrt(n1[r] * n2[r]);
  std::mt19937_64 rng(5);
  std::normal_distribution<double> z(0, 1);
  const int draws = 4000;
  double s1 = 0, s2 = 0, s12 = 0;
  for (int k = 0; k < draws; ++k) {
    std::vector<double> y1(15), y2(15);
    for (int r = 0; r < 15; ++r) {
      const double a = z(rng), b = rho * a + std::sqrt(1 - rho * rho) * z(rng);
      const double f = std::sin(4 * x[r][0]);
      y1[r] = f + std::sqrt(n1[r]) * a, y2[r] = 2 * f + std::sqrt(n2[r]) * b;
    }
    const double a = GaussianProcess::with_hyperparameters(x, y1, n1, hp, true).mean(&u);
    const double b = GaussianProcess::with_hyperparameters(x, y2, n2, hp, true).mean(&u);
    s1 += a, s2 += b, s12 += a * b;
  }
  const double covariance = s12 / draws - (s1 / draws) * (s2 / draws);
  EXPECT_GT(predicted, 0);
  EXPECT_NEAR(covariance, predicted, 0.1 * predicted);  // about 5 standard errors of the estimate
}

TEST(Bayes, TheLikelihoodCarriesTheEmulatorsSharedError) {
  // Two summaries in one block, noise correlation -0.6 (and none in a second run of the same
  // check): the likelihood's normal has the noise plus both emulator variances and, between them,
  // rho * sum_r w1_r w2_r sqrt(N1_r N2_r).
  std::vector<std::vector<double>> x;
  std::vector<double> y1, y2, n1, n2;
  for (int i = 0; i < 9; ++i) {
    const double a = (i % 3) / 2.0, b = (i / 3) / 2.0;
    x.push_back({a, b}), y1.push_back(a + b), y2.push_back(a - b), n1.push_back(0.04), n2.push_back(0.09);
  }
  GaussianProcessFit hp;
  hp.scales = {0.5, 0.5}, hp.amplitude = 1.0, hp.output_mean = 0, hp.output_sd = 1;
  const std::vector<double> u = {0.3, 0.6}, observed = {1.0, -0.2};
  for (double rho : {-0.6, 0.0}) {
    std::vector<GaussianProcess> gps = {GaussianProcess::with_hyperparameters(x, y1, n1, hp, true),
                                        GaussianProcess::with_hyperparameters(x, y2, n2, hp, true)};
    double m1 = 0, v1 = 0, m2 = 0, v2 = 0;
    Eigen::VectorXd w1, w2;
    gps[0].predict(u.data(), m1, v1, w1);
    gps[1].predict(u.data(), m2, v2, w2);
    Eigen::Matrix2d noise;
    noise << 0.04, rho * 0.06, rho * 0.06, 0.09;
    const EmulatedLikelihood like(gps, noise, {{0, 1}}, {0.0}, {0.04, 0.09}, observed);
    Eigen::Matrix2d c = noise;
    c(0, 0) += v1, c(1, 1) += v2;
    c(0, 1) = c(1, 0) = noise(0, 1) + rho * w1.dot(w2) * 0.06;
    const Eigen::Vector2d r(observed[0] - m1, observed[1] - m2);
    const double expected = -0.5 * (r.dot(c.inverse() * r) + std::log(c.determinant()) + 2 * std::log(2 * kPi));
    EXPECT_NEAR(like.at(u).log_likelihood, expected, 1e-10) << rho;
  }
}

TEST(Emulator, BadDataIsRefused) {
  EXPECT_THROW(GaussianProcess::fit({{0.1}, {0.2}}, {1, 2}, {0.1, 0.1}), std::invalid_argument);  // too few
  EXPECT_THROW(GaussianProcess::fit({{0.1}, {0.2}, {0.3}}, {1, 2, 3}, {0.1, 0.0, 0.1}), std::invalid_argument);
  EXPECT_THROW(GaussianProcess::fit({{0.1}, {0.2}, {0.3}}, {1, NAN, 3}, {0.1, 0.1, 0.1}), std::invalid_argument);
}

TEST(Mcmc, GaussianLinearModelMatchesTheAnalyticPosterior) {
  // y_i = a + b t_i + e_i, e ~ N(0, 0.1^2), flat prior on a box far wider than the posterior:
  // the posterior is N(mu, (X^T X / s^2)^-1).
  const int n = 10;
  const double s = 0.1, e[n] = {0.05, -0.12, 0.08, 0.01, -0.03, 0.11, -0.07, 0.02, -0.09, 0.04};
  Eigen::MatrixXd X(n, 2);
  Eigen::VectorXd y(n);
  for (int i = 0; i < n; ++i) X(i, 0) = 1, X(i, 1) = i / 9.0, y(i) = 1 + 2 * (i / 9.0) + e[i];
  const Eigen::Matrix2d cov = (X.transpose() * X / (s * s)).inverse();
  const Eigen::Vector2d mu = cov * X.transpose() * y / (s * s);
  const LogDensity ld = [&](const std::vector<double>& p) {
    const Eigen::VectorXd r = y - X * Eigen::Vector2d(p[0], p[1]);
    return -0.5 * r.squaredNorm() / (s * s);
  };
  ChainOptions o;
  o.seed = 11;
  const ChainResult r = sample_chains(ld, {{1, 2}, {0.9, 2.1}, {1.1, 1.9}, {1, 2.2}}, Eigen::Matrix2d::Identity() * 0.01,
                                      {-10, -10}, {10, 10}, o);
  for (int j = 0; j < 2; ++j) {
    std::vector<double> v;
    for (const auto& c : r.chains)
      for (const auto& p : c) v.push_back(p[j]);
    double m = 0, var = 0;
    for (double x : v) m += x / v.size();
    for (double x : v) var += (x - m) * (x - m) / (v.size() - 1);
    const double sd = std::sqrt(cov(j, j)), mcse = sd / std::sqrt(r.ess[j]);
    EXPECT_NEAR(m, mu(j), 3 * mcse) << "parameter " << j;
    // The sd's Monte Carlo error is about sd / sqrt(2 ESS).
    EXPECT_NEAR(std::sqrt(var), sd, 3 * sd / std::sqrt(2 * r.ess[j])) << "parameter " << j;
    EXPECT_LT(r.rhat[j], 1.01);
    EXPECT_GT(r.ess[j], 400);
  }
  for (double a : r.acceptance) EXPECT_GT(a, 0.15);
}

TEST(Mcmc, RhatSeesChainsThatDisagreeAndEssSeesCorrelation) {
  std::mt19937_64 rng(5);
  std::normal_distribution<double> g(0, 1);
  std::vector<std::vector<double>> same(4), apart(4), sticky(4);
  for (int c = 0; c < 4; ++c) {
    double ar = 0;
    for (int i = 0; i < 1000; ++i) {
      same[c].push_back(g(rng));
      apart[c].push_back(g(rng) + (c == 3 ? 1.0 : 0.0));
      ar = 0.95 * ar + std::sqrt(1 - 0.95 * 0.95) * g(rng);
      sticky[c].push_back(ar);
    }
  }
  EXPECT_LT(rank_normalised_rhat(same), 1.01);
  EXPECT_GT(rank_normalised_rhat(apart), 1.05);
  EXPECT_GT(bulk_ess(same), 3000);  // independent draws: about 4000
  // AR(1) with rho 0.95: ESS about N (1 - rho) / (1 + rho) = 4000 / 39.
  EXPECT_GT(bulk_ess(sticky), 50);
  EXPECT_LT(bulk_ess(sticky), 200);
}

TEST(Sobol, IshigamiIndicesCoverTheAnalyticValues) {
  // Ishigami (a = 7, b = 0.1) on [-pi, pi]^3: S1 = (0.3139, 0.4424, 0), ST = (0.5576, 0.4424, 0.2437).
  OT::Log::Show(OT::Log::NONE);
  const double pi = kPi;
  const VectorFunction f = [pi](const std::vector<double>& u) {
    const double x1 = -pi + 2 * pi * u[0], x2 = -pi + 2 * pi * u[1], x3 = -pi + 2 * pi * u[2];
    return std::vector<double>{std::sin(x1) + 7 * std::sin(x2) * std::sin(x2) + 0.1 * std::pow(x3, 4) * std::sin(x1)};
  };
  const auto s = sobol_indices(f, 3, 1, {}, 20000, 42);
  const double s1[3] = {0.3139, 0.4424, 0.0}, st[3] = {0.5576, 0.4424, 0.2437};
  for (int j = 0; j < 3; ++j) {
    EXPECT_LE(s[0].first_low[j], s1[j]) << j;
    EXPECT_GE(s[0].first_high[j], s1[j]) << j;
    EXPECT_LE(s[0].total_low[j], st[j]) << j;
    EXPECT_GE(s[0].total_high[j], st[j]) << j;
    EXPECT_LT(s[0].first_high[j] - s[0].first_low[j], 0.1) << j;  // intervals that say something
  }
}

TEST(Sobol, EveryIntervalHoldsItsEstimateAndOneInputHasIndicesOfOne) {
  // Two outputs, one a thousandth of the other: the indices, and their intervals, do not depend on
  // the output's scale. (OpenTURNS 1.20's bootstrap intervals for one input scaled with it.)
  for (size_t d : {1u, 2u, 3u}) {
    const VectorFunction f = [d](const std::vector<double>& u) {
      double s = 0;
      for (size_t j = 0; j < d; ++j) s += (j + 1) * u[j] + 0.1 * std::sin(6 * u[j]);
      return std::vector<double>{s, 1e-3 * s};
    };
    const auto r = sobol_indices(f, d, 2, {}, 4000, 7);
    for (size_t j = 0; j < d; ++j) {
      for (size_t k = 0; k < 2; ++k) {
        EXPECT_LE(r[k].first_low[j], r[k].first[j]) << d << " " << j;
        EXPECT_GE(r[k].first_high[j], r[k].first[j]) << d << " " << j;
        EXPECT_LE(r[k].total_low[j], r[k].total[j]) << d << " " << j;
        EXPECT_GE(r[k].total_high[j], r[k].total[j]) << d << " " << j;
      }
      EXPECT_NEAR(r[0].first[j], r[1].first[j], 1e-9);
      EXPECT_NEAR(r[0].first_high[j] - r[0].first_low[j], r[1].first_high[j] - r[1].first_low[j], 0.02) << d << " " << j;
    }
    if (d == 1) {
      EXPECT_EQ(r[0].first[0], 1.0);
      EXPECT_EQ(r[0].total[0], 1.0);
    }
  }
}

TEST(Bayes, MaximinDesignIsALatinHypercube) {
  OT::Log::Show(OT::Log::NONE);
  const auto x = maximin_lhs(20, 3, 9);
  ASSERT_EQ(x.size(), 20u);
  for (int j = 0; j < 3; ++j) {
    std::vector<int> hits(20, 0);
    for (const auto& p : x) hits[static_cast<int>(p[j] * 20)] += 1;
    for (int h : hits) EXPECT_EQ(h, 1);
  }
  EXPECT_EQ(maximin_lhs(20, 3, 9), x);  // deterministic in its seed
}

TEST(Bayes, APosteriorStillMovingAtTheRoundLimitIsNotConverged) {
  BayesResult r;
  r.posterior.resize(2);
  r.posterior[1].identification.not_identified = "the 90 % interval spans 80 % of the box";
  r.posterior[1].identification.notes = {"against the box's upper bound"};
  r.stop = BayesStop::round_limit;
  r.stop_reason = "round limit: 3 adaptive rounds";
  r.last_shift = 0.05, r.max_variance_ratio_hpd = 0.08;  // settled: the verdicts stand
  BayesResult settled = r;
  mark_unsettled(settled);
  EXPECT_FALSE(settled.converged);
  EXPECT_EQ(settled.posterior[0].identification.verdict(), Verdict::identified);
  EXPECT_EQ(settled.posterior[0].identification.text(), "identified");
  EXPECT_EQ(settled.posterior[1].identification.verdict(), Verdict::not_identified);
  EXPECT_EQ(settled.posterior[1].identification.text(), "not identified: the 90 % interval spans 80 % of the box; against the box's upper bound");
  r.max_variance_ratio_hpd = 37;  // the emulator is far less sure than the noise where the posterior sits
  mark_unsettled(r);
  EXPECT_EQ(r.posterior[0].identification.verdict(), Verdict::not_converged);
  EXPECT_EQ(r.posterior[0].identification.text().rfind("not converged: in the last round", 0), 0u) << r.posterior[0].identification.text();
  EXPECT_EQ(r.posterior[1].identification.verdict(), Verdict::not_converged);
  const std::string t = r.posterior[1].identification.text();
  EXPECT_EQ(t.rfind("not converged: ", 0), 0u) << t;
  EXPECT_NE(t.find("; not identified: the 90 % interval spans 80 % of the box; against the box's upper bound"), std::string::npos) << t;
  mark_unsettled(r);  // marking twice changes nothing
  EXPECT_EQ(r.posterior[1].identification.text(), t);
  BayesResult done;
  done.posterior.resize(1);
  done.stop = BayesStop::converged;
  done.stop_reason = "a reworded message decides nothing";
  done.max_variance_ratio_hpd = 37;  // the convergence rule itself stopped it: nothing to mark
  mark_unsettled(done);
  EXPECT_TRUE(done.converged);
  EXPECT_EQ(done.posterior[0].identification.text(), "identified");
}

// A simulator whose packing noise is five times smaller where the truth is (u = 0.2) than at the
// box centre. With posterior_replicates the noise is measured again at the first posterior's median:
// those runs are there, S is theirs, and the posterior narrows to what that noise allows.
TEST(Bayes, TheNoiseIsMeasuredAgainAtTheFirstPosteriorsMedian) {
  auto noise_sd = [](double u) { return 0.01 + 0.133 * std::abs(u - 0.2); };  // 0.01 at the truth, 0.05 at the centre
  const BatchSimulator sim = [&](const std::vector<RunRequest>& req) {
    std::vector<RunResult> out;
    for (const RunRequest& r : req) {
      std::mt19937_64 rng(9000 + static_cast<uint64_t>(r.seed_index));
      std::normal_distribution<double> g(0, 1);
      const double u = r.unit[0], shift = g(rng), own = g(rng);
      out.push_back({true, "ok", {u + noise_sd(u) * shift, 2 * u + noise_sd(u) * (0.6 * shift + 0.8 * own)}});
    }
    return out;
  };
  BayesProblem pr;
  pr.dimension = 1;
  pr.summary_names = {"a", "b"};
  pr.summary_block = {0, 0};
  pr.observed = {0.2 + 0.004, 0.4 - 0.003};
  BayesOptions centre;
  centre.seed = 3;
  BayesOptions moved = centre;
  moved.posterior_replicates = 15;
  const BayesResult c = bayes_calibrate(pr, sim, centre), m = bayes_calibrate(pr, sim, moved);

  std::vector<const DesignPoint*> there;
  for (const DesignPoint& d : m.design)
    if (d.request.round == "replicate at posterior") there.push_back(&d);
  ASSERT_EQ(there.size(), 15u);
  const double at = there.front()->request.unit[0];
  EXPECT_NEAR(at, 0.2, 0.05);  // the first posterior's median, on the centre's noise
  for (const DesignPoint* d : there) EXPECT_EQ(d->request.unit[0], at);
  double mean[2] = {0, 0}, cov[2][2] = {{0, 0}, {0, 0}};
  for (const DesignPoint* d : there)
    for (int i = 0; i < 2; ++i) mean[i] += d->result.summaries[i] / 15;
  for (const DesignPoint* d : there)
    for (int i = 0; i < 2; ++i)
      for (int j = 0; j < 2; ++j) cov[i][j] += (d->result.summaries[i] - mean[i]) * (d->result.summaries[j] - mean[j]) / 14;
  for (int i = 0; i < 2; ++i)
    for (int j = 0; j < 2; ++j) EXPECT_NEAR(m.noise_covariance[i][j], cov[i][j], 1e-15);
  EXPECT_EQ(m.replicates_ok, 15);
  std::map<std::string, int> by_round;
  for (const DesignPoint& d : m.design) by_round[d.request.round.substr(0, 8)] += 1;
  EXPECT_EQ(by_round["replicat"], 20 + 15);
  EXPECT_EQ(by_round["initial"], 10);
  EXPECT_EQ(m.runs, static_cast<long>(m.design.size()));
  EXPECT_LT(m.noise_covariance[0][0], 0.1 * c.noise_covariance[0][0]);  // 0.012^2 against 0.05^2, about
  const double width_centre = c.posterior[0].q95 - c.posterior[0].q05, width_moved = m.posterior[0].q95 - m.posterior[0].q05;
  EXPECT_LT(width_moved, 0.5 * width_centre) << width_moved << " against " << width_centre;
  EXPECT_LE(m.posterior[0].q05, 0.2);
  EXPECT_GE(m.posterior[0].q95, 0.2);

  std::string error;
  BayesOptions bad = moved;
  bad.posterior_replicates = 4;  // 2 summaries need 5
  EXPECT_FALSE(bad.IsValid(1, 2, &error));
  EXPECT_NE(error.find("posterior replicates: 4 runs"), std::string::npos) << error;
  bad = moved, bad.noise_varies = true;
  EXPECT_FALSE(bad.IsValid(1, 2, &error));
  EXPECT_FALSE(moved.IsValid(1, 2, &error, 3, 1));  // not with control inputs
  bad = moved, bad.max_runs = 44;                   // 20 + 10 + 15 = 45 before any round
  EXPECT_FALSE(bad.IsValid(1, 2, &error));
  EXPECT_TRUE(moved.IsValid(1, 2, &error));
}

// Design runs whose noise variance grows as e^(2 (u0 - 0.5)) over the box: fit with the centre's
// noise, their residuals give back that slope (BayesOptions::noise_varies), and none along u1.
TEST(Bayes, TheNoiseShapeIsReadFromTheResiduals) {
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u01(0, 1);
  std::normal_distribution<double> g(0, 1);
  const double sd = 0.05;
  std::vector<GaussianProcess> gps;
  for (int summary = 0; summary < 2; ++summary) {
    std::vector<std::vector<double>> x;
    std::vector<double> y, nugget;
    for (int i = 0; i < 150; ++i) {
      const std::vector<double> u = {u01(rng), u01(rng)};
      x.push_back(u);
      y.push_back(1 + u[0] + 0.5 * u[1] * u[1] + sd * std::exp(u[0] - 0.5) * g(rng));
      nugget.push_back(sd * sd);
    }
    x.push_back({0.5, 0.5});  // the replicates' mean, last, as fit_emulators puts it
    y.push_back(1.5 + 0.125 + sd / std::sqrt(20.0) * g(rng));
    nugget.push_back(sd * sd / 20);
    gps.push_back(GaussianProcess::fit(x, y, nugget));
  }
  const NoiseShape shape = bayes_parts::fit_noise_shape(gps, 2);
  ASSERT_EQ(shape.slope.size(), 2u);
  EXPECT_NEAR(shape.slope[0], 2.0, 0.8);  // 1.8 standard errors of a slope from 300 residuals (0.44); found 2.39
  EXPECT_NEAR(shape.slope[1], 0.0, 0.8);  // found 0.57
  EXPECT_NEAR(shape.factor({0.5, 0.9}), std::exp(0.4 * shape.slope[1]), 1e-12);
}

TEST(Bayes, CurveSummaries) {
  // q = 2 MPa eps / (1 + 20 eps) to 10 %: peak 66.7 kPa at the end, half of it where
  // 2e6 eps / (1 + 20 eps) = 33.3e3 (eps 0.025 exactly on a point).
  std::vector<double> eps, q, ev;
  for (int i = 1; i <= 40; ++i) eps.push_back(0.0025 * i), q.push_back(2e6 * eps.back() / (1 + 20 * eps.back())), ev.push_back(-0.001 * i);
  const auto s = curve_summaries(eps, q, ev);
  ASSERT_EQ(s.size(), 3u);
  EXPECT_NEAR(s[0], std::log(2e6 * 0.1 / 3), 1e-12);
  const double half = 0.5 * 2e6 * 0.1 / 3;
  double eps50 = 0;
  for (size_t i = 1; i < eps.size(); ++i)
    if (q[i] >= half) {
      eps50 = eps[i - 1] + (half - q[i - 1]) / (q[i] - q[i - 1]) * (eps[i] - eps[i - 1]);
      break;
    }
  EXPECT_NEAR(s[1], std::log(half / eps50), 1e-12);
  EXPECT_DOUBLE_EQ(s[2], -0.04);
  const std::vector<double> broken(40, 0.25);
  const auto with_bonds = curve_summaries(eps, q, ev, broken);
  ASSERT_EQ(with_bonds.size(), 4u);
  EXPECT_DOUBLE_EQ(with_bonds[3], 0.25);
  EXPECT_EQ(curve_summary_names(true, true).back(), "broken_end");
  EXPECT_EQ(curve_summaries(eps, q, {}, broken).size(), 3u);  // no eps_v column: q, E50, broken
  EXPECT_EQ(curve_summaries(eps, std::vector<double>(40, -1.0), {}).size(), 2u);
  EXPECT_TRUE(std::isnan(curve_summaries(eps, std::vector<double>(40, -1.0), {})[0]));
}

TEST(Bayes, AMeanCurvePeaksLowerThanItsRuns) {
  // Two runs that peak at 2 at different strains: their mean curve [0, 1, 1] peaks at 1, so a
  // mean-curve target's log q_peak is log 1 - log 2 below the runs' own. E50: the runs have 2 and 2/3
  // (half the peak at strain 0.5 and 1.5), the mean curve 1 (0.5 at strain 0.5).
  const std::vector<double> eps = {0, 1, 2};
  const std::vector<std::vector<double>> runs = {{0, 2, 0}, {0, 0, 2}};
  const auto off = mean_curve_offset(eps, runs, 2, 3, 7);
  ASSERT_EQ(off.size(), 3u);
  EXPECT_NEAR(off[0], -std::log(2.0), 1e-12);
  EXPECT_NEAR(off[1], std::log(1.0) - 0.5 * (std::log(2.0) + std::log(2.0 / 3.0)), 1e-12);
  EXPECT_EQ(off[2], 0.0);  // the end value of a mean curve is the mean of the ends
  // One specimen, or runs that are all alike: nothing to correct.
  EXPECT_EQ(mean_curve_offset(eps, runs, 1, 3, 7), std::vector<double>(3, 0.0));
  const std::vector<std::vector<double>> alike(5, std::vector<double>{0, 1.5, 1});
  for (double v : mean_curve_offset(eps, alike, 3, 2, 7)) EXPECT_NEAR(v, 0.0, 1e-12);  // rounding of 1000 summed logs
  // Random 3-subsets of 5 different runs: a mean never peaks above its highest run, and here below the mean peak.
  const std::vector<std::vector<double>> five = {{0, 2, 1}, {0, 1, 2}, {0, 1.8, 1.2}, {0, 1.1, 1.9}, {0, 1.5, 1.5}};
  EXPECT_LT(mean_curve_offset(eps, five, 3, 2, 7)[0], 0.0);
  EXPECT_THROW(mean_curve_offset(eps, runs, 3, 3, 7), std::invalid_argument);  // a mean of 3 from 2 runs
}

TEST(Prediction, DrawsArePickedEvenlyThroughInterleavedChainsAndReadBackFromTheCsv) {
  // Two chains of four draws: interleaved c1[0], c2[0], c1[1], ...; four picks take every second.
  std::vector<std::vector<std::vector<double>>> chains(2);
  for (int c = 0; c < 2; ++c)
    for (int i = 0; i < 4; ++i) chains[c].push_back({10.0 * (c + 1) + i, -1.0 * i});
  const auto picks = interleaved_picks(chains, 4);
  ASSERT_EQ(picks.size(), 4u);
  for (int k = 0; k < 4; ++k) EXPECT_EQ(picks[k][0], 20 + k);
  EXPECT_EQ(interleaved_picks(chains, 1)[0][0], 12);  // the middle of the eight
  EXPECT_TRUE(interleaved_picks({}, 3).empty());

  const std::string path = ::testing::TempDir() + "posterior_samples.csv";
  {
    std::FILE* f = std::fopen(path.c_str(), "w");
    std::fputs("chain,iteration,material.friction_deg,material.young_pa,log_post,log_lik,emulator_variance_ratio\n", f);
    for (int c = 0; c < 2; ++c)
      for (int i = 0; i < 4; ++i) std::fprintf(f, "%d,%d,%.17g,%.17g,0,0,0\n", c + 1, i + 1, chains[c][i][0], chains[c][i][1]);
    std::fclose(f);
  }
  const PosteriorDraws d = read_posterior_samples(path);
  EXPECT_EQ(d.names, (std::vector<std::string>{"material.friction_deg", "material.young_pa"}));
  EXPECT_EQ(d.chains, chains);
  {
    std::FILE* f = std::fopen(path.c_str(), "w");
    std::fputs("chain,iteration,material.friction_deg,log_post\n2,1,30,0\n", f);  // chain 2 before chain 1
    std::fclose(f);
  }
  EXPECT_THROW(read_posterior_samples(path), SpecError);
  {
    std::FILE* f = std::fopen(path.c_str(), "w");
    std::fputs("chain,iteration,material.friction_deg,log_post\n0,1,30,0\n", f);  // chains are numbered from 1
    std::fclose(f);
  }
  EXPECT_THROW(read_posterior_samples(path), SpecError);
}
