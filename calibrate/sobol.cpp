#include "sobol.hpp"

#include <openturns/OT.hxx>

#include "openturns_setup.hpp"

#include <stdexcept>

namespace demcal {

std::vector<SobolIndices> sobol_indices(const VectorFunction& f, size_t d, size_t outputs,
                                        const std::vector<std::vector<double>>& marginals, size_t base_size,
                                        uint64_t seed, size_t bootstrap) {
  if (!marginals.empty() && marginals.size() != d) throw std::invalid_argument("sobol_indices: one marginal sample per input");
  if (d == 1) {
    // One input carries all the variance: both indices are 1 by definition. (OpenTURNS 1.20's
    // bootstrap interval is not normalised for a single input: it came out as [0.05, 0.06] around
    // S1 = 1.01, and scaled with the output's variance; docs/validation/calibration-coverage.md.)
    SobolIndices one{{1.0}, {1.0}, {1.0}, {1.0}, {1.0}, {1.0}};
    return std::vector<SobolIndices>(outputs, one);
  }
  use_openturns_deterministically();
  OT::RandomGenerator::SetSeed(seed);
  OT::Collection<OT::Distribution> inputs;
  for (size_t j = 0; j < d; ++j) {
    if (marginals.empty()) {
      inputs.add(OT::Uniform(0.0, 1.0));
    } else {
      OT::Sample s(marginals[j].size(), 1);
      for (size_t i = 0; i < marginals[j].size(); ++i) s(i, 0) = marginals[j][i];
      // Kept inside the box the sample came from.
      inputs.add(OT::TruncatedDistribution(OT::KernelSmoothing().build(s), 0.0, 1.0));
    }
  }
  const OT::ComposedDistribution distribution(inputs);
  const OT::Sample x = OT::SobolIndicesExperiment(distribution, base_size).generate();
  OT::Sample y(x.getSize(), outputs);
  std::vector<double> u(d);
  for (size_t i = 0; i < x.getSize(); ++i) {
    for (size_t j = 0; j < d; ++j) u[j] = x(i, j);
    const std::vector<double> v = f(u);
    if (v.size() != outputs) throw std::invalid_argument("sobol_indices: the function returned the wrong number of outputs");
    for (size_t k = 0; k < outputs; ++k) y(i, k) = v[k];
  }
  std::vector<SobolIndices> out;
  for (size_t k = 0; k < outputs; ++k) {
    OT::SaltelliSensitivityAlgorithm algo(x, y.getMarginal(k), base_size);
    algo.setBootstrapSize(bootstrap);
    algo.setConfidenceLevel(0.95);
    const OT::Point s1 = algo.getFirstOrderIndices(), st = algo.getTotalOrderIndices();
    const OT::Interval i1 = algo.getFirstOrderIndicesInterval(), it = algo.getTotalOrderIndicesInterval();
    SobolIndices r;
    for (size_t j = 0; j < d; ++j) {
      r.first.push_back(s1[j]), r.total.push_back(st[j]);
      r.first_low.push_back(i1.getLowerBound()[j]), r.first_high.push_back(i1.getUpperBound()[j]);
      r.total_low.push_back(it.getLowerBound()[j]), r.total_high.push_back(it.getUpperBound()[j]);
    }
    out.push_back(std::move(r));
  }
  return out;
}

}  // namespace demcal
