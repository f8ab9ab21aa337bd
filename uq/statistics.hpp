#pragma once
// Replica statistics (Jimenez et al. section 2.3): mean, unbiased S, Student-t 95 % halfwidth
// t_{0.975, n-1} S / sqrt(n), cov_ci = halfwidth / mean (the paper's CoV), cov_classic = S / mean;
// and the critical cell size rule.
#include <optional>
#include <cmath>
#include <string>
#include <vector>

namespace demcal {

struct SampleStats {
  int n = 0;
  double mean = NAN, sd = NAN, halfwidth95 = NAN, cov_ci = NAN, cov_classic = NAN;
};

// Non-finite values (a failed fit, a failed run) are left out and not counted in n.
// With n < 2 only the mean (n = 1) is defined; the rest stay NaN.
SampleStats sample_stats(const std::vector<double>& values, double confidence = 0.95);
// The same from n, the mean and S (e.g. read back from the database).
SampleStats stats_from_moments(int n, double mean, double sd, double confidence = 0.95);

// Two-sided Student-t quantile t_{(1+confidence)/2, dof} (GSL).
double student_t_quantile(double confidence, int dof);

// Critical N: the smallest tested N from which cov_ci of every quantity stays below threshold for
// that N and all larger ones. covs[q][k] is quantity q at sizes[k] (sizes ascending); a NaN cov
// never qualifies. Returns nothing when no tested N qualifies.
std::optional<long> critical_size(const std::vector<long>& sizes, const std::vector<std::vector<double>>& covs,
                                  double threshold);

}  // namespace demcal
