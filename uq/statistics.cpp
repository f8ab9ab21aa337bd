#include "statistics.hpp"

#include <gsl/gsl_cdf.h>
#include <gsl/gsl_statistics_double.h>

#include <cmath>

namespace demcal {

double student_t_quantile(double confidence, int dof) { return gsl_cdf_tdist_Pinv(0.5 * (1.0 + confidence), dof); }

SampleStats sample_stats(const std::vector<double>& values, double confidence) {
  std::vector<double> v;
  for (double x : values)
    if (std::isfinite(x)) v.push_back(x);
  SampleStats s;
  s.n = static_cast<int>(v.size());
  if (s.n == 0) return s;
  const double mean = gsl_stats_mean(v.data(), 1, v.size());
  const double sd = s.n < 2 ? NAN : gsl_stats_sd_m(v.data(), 1, v.size(), mean);  // unbiased (n - 1)
  return stats_from_moments(s.n, mean, sd, confidence);
}

SampleStats stats_from_moments(int n, double mean, double sd, double confidence) {
  SampleStats s;
  s.n = n;
  if (n == 0) return s;
  s.mean = mean;
  if (n < 2) return s;
  s.sd = sd;
  s.halfwidth95 = student_t_quantile(confidence, n - 1) * sd / std::sqrt(static_cast<double>(n));
  s.cov_ci = s.halfwidth95 / std::abs(mean);
  s.cov_classic = sd / std::abs(mean);
  return s;
}

std::optional<long> critical_size(const std::vector<long>& sizes, const std::vector<std::vector<double>>& covs,
                                  double threshold) {
  auto all_below = [&](size_t k) {
    for (const auto& q : covs)
      if (!(k < q.size() && q[k] < threshold)) return false;  // NaN fails too
    return true;
  };
  std::optional<long> found;
  // Walk down from the largest N while every quantity stays below: the last N reached is N_c.
  for (size_t k = sizes.size(); k-- > 0;) {
    if (!all_below(k)) break;
    found = sizes[k];
  }
  return found;
}

}  // namespace demcal
