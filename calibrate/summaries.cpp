#include "summaries.hpp"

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

}  // namespace demcal
