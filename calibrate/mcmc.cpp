#include "mcmc.hpp"

#include <openturns/OT.hxx>

#include "openturns_setup.hpp"
#include <gsl/gsl_cdf.h>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <stdexcept>

namespace demcal {

namespace {
// The log density as an OpenTURNS function (one input point, one output).
class LogDensityEvaluation : public OT::EvaluationImplementation {
 public:
  LogDensityEvaluation(const LogDensity* f, size_t d) : f_(f), d_(d) {}
  LogDensityEvaluation* clone() const override { return new LogDensityEvaluation(*this); }
  OT::Point operator()(const OT::Point& p) const override {
    std::vector<double> u(p.begin(), p.end());
    const double v = (*f_)(u);
    return OT::Point(1, std::isfinite(v) ? v : -1e300);
  }
  OT::UnsignedInteger getInputDimension() const override { return d_; }
  OT::UnsignedInteger getOutputDimension() const override { return 1; }

 private:
  const LogDensity* f_;
  size_t d_;
};

OT::Normal proposal_of(const Eigen::MatrixXd& cov) {
  const Eigen::Index d = cov.rows();
  OT::CovarianceMatrix c(d);
  for (Eigen::Index i = 0; i < d; ++i)
    for (Eigen::Index j = 0; j <= i; ++j) c(i, j) = cov(i, j);
  return OT::Normal(OT::Point(d, 0.0), c);
}

// A positive-definite copy: eigenvalues floored at a millionth of the largest (and above zero).
Eigen::MatrixXd regularised(const Eigen::MatrixXd& cov, double floor_variance) {
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(cov);
  Eigen::VectorXd ev = es.eigenvalues();
  const double top = std::max(ev.maxCoeff(), floor_variance);
  for (Eigen::Index i = 0; i < ev.size(); ++i) ev(i) = std::max(ev(i), std::max(1e-6 * top, floor_variance));
  return es.eigenvectors() * ev.asDiagonal() * es.eigenvectors().transpose();
}

double variance(const std::vector<double>& x) {
  const double m = std::accumulate(x.begin(), x.end(), 0.0) / x.size();
  double s = 0;
  for (double v : x) s += (v - m) * (v - m);
  return s / (x.size() - 1);
}

std::vector<std::vector<double>> split(const std::vector<std::vector<double>>& draws) {
  std::vector<std::vector<double>> out;
  for (const auto& c : draws) {
    const size_t h = c.size() / 2;
    out.emplace_back(c.begin(), c.begin() + h);
    out.emplace_back(c.end() - h, c.end());  // drops the middle draw of an odd chain
  }
  return out;
}

// Normal scores of the pooled ranks (average ranks for ties), Blom's offset.
std::vector<std::vector<double>> rank_normalised(const std::vector<std::vector<double>>& chains) {
  std::vector<std::pair<double, size_t>> all;
  for (size_t c = 0; c < chains.size(); ++c)
    for (size_t i = 0; i < chains[c].size(); ++i) all.push_back({chains[c][i], c * chains[0].size() + i});
  std::sort(all.begin(), all.end());
  const double s = static_cast<double>(all.size());
  std::vector<std::vector<double>> z(chains.size(), std::vector<double>(chains[0].size()));
  for (size_t k = 0; k < all.size();) {
    size_t e = k;
    while (e < all.size() && all[e].first == all[k].first) ++e;
    const double rank = 0.5 * (k + 1 + e);  // average of ranks k+1 .. e
    const double score = gsl_cdf_ugaussian_Pinv((rank - 0.375) / (s + 0.25));
    for (size_t j = k; j < e; ++j) z[all[j].second / chains[0].size()][all[j].second % chains[0].size()] = score;
    k = e;
  }
  return z;
}

double plain_rhat(const std::vector<std::vector<double>>& chains) {
  const double n = static_cast<double>(chains[0].size());
  std::vector<double> means;
  double w = 0;
  for (const auto& c : chains) {
    means.push_back(std::accumulate(c.begin(), c.end(), 0.0) / n);
    w += variance(c) / chains.size();
  }
  const double b = n * variance(means);
  if (!(w > 0)) return NAN;
  return std::sqrt(((n - 1) / n * w + b / n) / w);
}

void check_draws(const std::vector<std::vector<double>>& draws) {
  if (draws.size() < 1 || draws[0].size() < 4) throw std::invalid_argument("diagnostics: need chains of at least 4 draws");
  for (const auto& c : draws)
    if (c.size() != draws[0].size()) throw std::invalid_argument("diagnostics: chains of different lengths");
}
}  // namespace

double rank_normalised_rhat(const std::vector<std::vector<double>>& draws) {
  check_draws(draws);
  const auto halves = split(draws);
  const double bulk = plain_rhat(rank_normalised(halves));
  // Folded: the same on |x - median|, which sees chains that differ in spread.
  std::vector<double> pooled;
  for (const auto& c : halves) pooled.insert(pooled.end(), c.begin(), c.end());
  std::nth_element(pooled.begin(), pooled.begin() + pooled.size() / 2, pooled.end());
  const double median = pooled[pooled.size() / 2];
  auto folded = halves;
  for (auto& c : folded)
    for (double& v : c) v = std::abs(v - median);
  return std::max(bulk, plain_rhat(rank_normalised(folded)));
}

double bulk_ess(const std::vector<std::vector<double>>& draws) {
  check_draws(draws);
  const auto z = rank_normalised(split(draws));
  const size_t m = z.size(), n = z[0].size();
  // Autocovariances per chain; the multi-chain autocorrelation of Stan (Geyer's initial monotone sequence).
  std::vector<std::vector<double>> acov(m, std::vector<double>(n, 0.0));
  std::vector<double> means(m);
  for (size_t c = 0; c < m; ++c) {
    means[c] = std::accumulate(z[c].begin(), z[c].end(), 0.0) / n;
  }
  auto acov_at = [&](size_t c, size_t t) {
    double s = 0;
    for (size_t i = 0; i + t < n; ++i) s += (z[c][i] - means[c]) * (z[c][i + t] - means[c]);
    return s / n;
  };
  double w = 0;
  for (size_t c = 0; c < m; ++c) w += acov_at(c, 0) * n / (n - 1) / m;
  const double var_plus = w * (n - 1) / n + (m > 1 ? variance(means) : 0.0);
  if (!(var_plus > 0)) return NAN;
  auto rho = [&](size_t t) {
    double a = 0;
    for (size_t c = 0; c < m; ++c) a += acov_at(c, t) / m;
    return 1 - (w - a) / var_plus;
  };
  double tau = -1, previous_pair = INFINITY;
  for (size_t t = 0; t + 1 < n; t += 2) {
    double pair = (t == 0 ? 1.0 : rho(t)) + rho(t + 1);
    if (pair < 0) break;
    pair = std::min(pair, previous_pair);  // monotone
    tau += 2 * pair;
    previous_pair = pair;
  }
  tau = std::max(tau, 1.0 / std::log10(static_cast<double>(m * n)));  // Stan's bound for antithetic chains
  return m * n / tau;
}

ChainResult sample_chains(const LogDensity& log_density, const std::vector<std::vector<double>>& starts,
                          const Eigen::MatrixXd& proposal_covariance, const std::vector<double>& lower,
                          const std::vector<double>& upper, const ChainOptions& o) {
  use_openturns_deterministically();
  const size_t d = lower.size();
  if (starts.size() != static_cast<size_t>(o.chains) || o.chains < 2 || o.pilot < 10 || o.draws < 10)
    throw std::invalid_argument("sample_chains: need at least 2 chains, one start each, pilot and draws of 10 or more");
  const OT::Function f{LogDensityEvaluation(&log_density, d)};
  const OT::Interval support(OT::Point(lower.begin(), lower.end()), OT::Point(upper.begin(), upper.end()));
  double floor_variance = 1e-12;
  for (size_t j = 0; j < d; ++j) floor_variance = std::max(floor_variance, 1e-10 * (upper[j] - lower[j]) * (upper[j] - lower[j]));
  const Eigen::MatrixXd first = regularised(proposal_covariance, floor_variance);

  // Pilots: the scale adapts during OpenTURNS' burn-in (its default range of acceptance rates).
  std::vector<OT::Point> state;
  Eigen::MatrixXd pooled = Eigen::MatrixXd::Zero(d, d);
  for (int c = 0; c < o.chains; ++c) {
    OT::RandomGenerator::SetSeed(o.seed * 1000003ULL + 2 * c);
    OT::RandomWalkMetropolisHastings pilot(f, support, OT::Point(starts[c].begin(), starts[c].end()), proposal_of(first));
    pilot.setBurnIn(o.pilot / 2);
    const OT::Sample s = pilot.getSample(o.pilot - o.pilot / 2);
    state.push_back(s[s.getSize() - 1]);
    const OT::CovarianceMatrix cov = s.computeCovariance();
    for (size_t i = 0; i < d; ++i)
      for (size_t j = 0; j < d; ++j) pooled(i, j) += cov(i, j) / o.chains;
  }
  const Eigen::MatrixXd main_proposal = regularised(pooled * (2.38 * 2.38 / d), floor_variance);

  ChainResult r;
  for (int c = 0; c < o.chains; ++c) {
    OT::RandomGenerator::SetSeed(o.seed * 1000003ULL + 2 * c + 1);
    OT::RandomWalkMetropolisHastings chain(f, support, state[c], proposal_of(main_proposal));
    chain.setBurnIn(0);  // no adaptation in the kept draws: a valid Markov chain
    const OT::Sample s = chain.getSample(o.draws);
    r.acceptance.push_back(chain.getAcceptanceRate());
    std::vector<std::vector<double>> draws(s.getSize(), std::vector<double>(d));
    std::vector<double> ld(s.getSize());
    for (size_t i = 0; i < s.getSize(); ++i) {
      for (size_t j = 0; j < d; ++j) draws[i][j] = s(i, j);
      ld[i] = log_density(draws[i]);
    }
    r.chains.push_back(std::move(draws));
    r.log_density.push_back(std::move(ld));
  }
  for (size_t j = 0; j < d; ++j) {
    std::vector<std::vector<double>> per(o.chains);
    for (int c = 0; c < o.chains; ++c)
      for (const auto& p : r.chains[c]) per[c].push_back(p[j]);
    r.rhat.push_back(rank_normalised_rhat(per));
    r.ess.push_back(bulk_ess(per));
  }
  return r;
}

}  // namespace demcal
