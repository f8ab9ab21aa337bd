#include "summaries.hpp"

#include <numeric>
#include <random>
#include <stdexcept>

#include <algorithm>
#include <cmath>

namespace demcal {

std::vector<std::string> curve_summary_names(bool with_volumetric_strain, bool with_broken_bonds) {
  std::vector<std::string> n = {"log_q_peak", "log_E50"};
  if (with_volumetric_strain) n.push_back("ev_end");
  if (with_broken_bonds) n.push_back("broken_end");
  return n;
}

std::vector<std::string> shear_summary_names(bool with_vertical_displacement) {
  std::vector<std::string> n = {"log_tau_peak", "log_K50"};
  if (with_vertical_displacement) n.push_back("dz_end");
  return n;
}

std::vector<double> curve_summaries(const std::vector<double>& eps, const std::vector<double>& q,
                                    const std::vector<double>& ev, const std::vector<double>& broken) {
  std::vector<double> s(2, NAN);
  if (!ev.empty()) s.push_back(ev.back());
  if (!broken.empty()) s.push_back(broken.back());
  if (q.empty() || q.size() != eps.size()) return s;
  const double peak = *std::max_element(q.begin(), q.end());
  if (!(peak > 0)) return s;
  s[0] = std::log(peak);
  double e0 = 0, q0 = 0;  // the test starts at the origin
  for (size_t i = 0; i < q.size(); ++i) {
    if (q[i] >= 0.5 * peak) {
      const double t = q[i] > q0 ? (0.5 * peak - q0) / (q[i] - q0) : 1.0;
      const double eps50 = e0 + t * (eps[i] - e0);
      if (eps50 > 0) s[1] = std::log(0.5 * peak / eps50);
      break;
    }
    e0 = eps[i], q0 = q[i];
  }
  return s;
}

std::vector<double> mean_curve_offset(const std::vector<double>& eps, const std::vector<std::vector<double>>& q_curves, int n,
                                      size_t summary_count, uint64_t seed, int subsets) {
  std::vector<double> offset(summary_count, 0.0);
  if (n <= 1) return offset;
  const size_t k = q_curves.size();
  if (static_cast<size_t>(n) > k)
    throw std::invalid_argument("mean_curve_offset: a mean of " + std::to_string(n) + " curves from " + std::to_string(k) + " runs");
  double own[2] = {0, 0};
  for (const auto& q : q_curves) {
    const std::vector<double> s = curve_summaries(eps, q, {});
    own[0] += s[0] / static_cast<double>(k), own[1] += s[1] / static_cast<double>(k);
  }
  std::mt19937_64 rng(seed);  // its sequence is fixed by the standard; the draw below avoids the library's distributions
  std::vector<size_t> pick(k);
  std::vector<double> mean(eps.size());
  double sum[2] = {0, 0};
  for (int r = 0; r < subsets; ++r) {
    std::iota(pick.begin(), pick.end(), size_t{0});
    for (int i = 0; i < n; ++i) std::swap(pick[i], pick[i + rng() % (k - i)]);  // partial Fisher-Yates
    std::fill(mean.begin(), mean.end(), 0.0);
    for (int i = 0; i < n; ++i)
      for (size_t j = 0; j < eps.size(); ++j) mean[j] += q_curves[pick[i]][j] / n;
    const std::vector<double> s = curve_summaries(eps, mean, {});
    sum[0] += s[0], sum[1] += s[1];
  }
  for (int c = 0; c < 2 && c < static_cast<int>(summary_count); ++c) offset[c] = sum[c] / subsets - own[c];
  return offset;
}

}  // namespace demcal
