#pragma once
// First-order and total Sobol indices of a vector function over the normalised box, by Saltelli's
// estimator (OpenTURNS SaltelliSensitivityAlgorithm) with bootstrap 95 % intervals. Inputs are
// independent: uniform on [0, 1] (the prior box), or each input's own marginal given as a sample
// (a posterior's marginals, smoothed by a kernel; their correlation is dropped, which Sobol
// indices, defined for independent inputs, require).
#include <cstdint>
#include <functional>
#include <vector>

namespace demcal {

struct SobolIndices {  // per input
  std::vector<double> first, first_low, first_high, total, total_low, total_high;
};

using VectorFunction = std::function<std::vector<double>(const std::vector<double>&)>;

// One SobolIndices per output of f. marginals empty: uniform inputs; else one sample per input.
// base_size N: the estimator evaluates f at N (d + 2) points.
std::vector<SobolIndices> sobol_indices(const VectorFunction& f, size_t inputs, size_t outputs,
                                        const std::vector<std::vector<double>>& marginals, size_t base_size,
                                        uint64_t seed, size_t bootstrap = 200);

}  // namespace demcal
