// The designs: the maximin Latin hypercube of the first runs, and the sequential batches drawn from
// the posterior.
#include "bayes_parts.hpp"

#include <openturns/OT.hxx>

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <stdexcept>

#include "openturns_setup.hpp"

namespace demcal {

std::vector<std::vector<double>> maximin_lhs(size_t n, size_t d, uint64_t seed) {
  use_openturns_deterministically();
  OT::RandomGenerator::SetSeed(seed);
  const OT::ComposedDistribution box(OT::Collection<OT::Distribution>(d, OT::Uniform(0.0, 1.0)));
  OT::LHSExperiment lhs(box, n);
  lhs.setAlwaysShuffle(true);
  OT::MonteCarloLHS search(lhs, 1000, OT::SpaceFillingMinDist());
  const OT::Sample s = search.generate();
  std::vector<std::vector<double>> out(n, std::vector<double>(d));
  for (size_t i = 0; i < n; ++i)
    for (size_t j = 0; j < d; ++j) out[i][j] = s(i, j);
  return out;
}

namespace bayes_parts {

namespace {
// Distance in units of the posterior's 90 % width per parameter (at least 0.02 and at most 0.2 of
// the box), so that a batch spreads over the posterior however narrow it is, and a wide posterior
// still finds room between the initial design's points.
double distance(const std::vector<double>& a, const std::vector<double>& b, const std::vector<double>& width) {
  double s = 0;
  for (size_t j = 0; j < a.size(); ++j) s += (a[j] - b[j]) * (a[j] - b[j]) / (width[j] * width[j]);
  return std::sqrt(s);
}

constexpr double kExclusionRadius = 0.25;  // of the posterior's 90 % widths

}  // namespace

// With control inputs a candidate draw goes to the block whose summaries the emulator is least sure
// of there, and keeps its distance only from that block's runs.
std::vector<Pick> next_batch(const EmulatedLikelihood& like, const ChainResult& c, const std::vector<DesignPoint>& design, int batch) {
  std::vector<double> width;
  const std::vector<double> q = quantiles_of(c, c.chains[0][0].size());
  for (size_t j = 0; j < q.size() / 3; ++j) width.push_back(std::clamp(q[3 * j + 2] - q[3 * j], 0.02, 0.2));
  // Candidates: the draws, thinned to about a thousand.
  size_t total = 0;
  for (const auto& chain : c.chains) total += chain.size();
  const size_t stride = std::max<size_t>(1, total / 1000);
  struct Scored {
    double score;
    Pick pick;
  };
  std::vector<Scored> scored;
  double top = -INFINITY;
  for (const auto& l : c.log_density)
    for (double v : l) top = std::max(top, v);
  size_t k = 0;
  for (size_t ch = 0; ch < c.chains.size(); ++ch)
    for (size_t i = 0; i < c.chains[ch].size(); ++i, ++k)
      if (k % stride == 0) {
        const auto t = like.at(c.chains[ch][i]);
        double ratio = t.variance_ratio;
        int block = -1;
        for (size_t b = 0; b < t.block_variance_ratio.size(); ++b)
          if (block < 0 || t.block_variance_ratio[b] > ratio) ratio = t.block_variance_ratio[b], block = static_cast<int>(b);
        scored.push_back({std::exp(c.log_density[ch][i] - top) * ratio, {c.chains[ch][i], block}});
      }
  std::stable_sort(scored.begin(), scored.end(), [](const Scored& a, const Scored& b) { return a.score > b.score; });
  std::vector<Pick> chosen;
  for (const Scored& s : scored) {
    if (static_cast<int>(chosen.size()) == batch) break;
    const Pick& u = s.pick;
    bool far = true;
    for (const Pick& x : chosen)
      if (x.block == u.block) far = far && distance(x.unit, u.unit, width) >= kExclusionRadius;
    for (const DesignPoint& d : design)
      if (u.block < 0 || d.request.block == u.block) far = far && distance(d.request.unit, u.unit, width) >= kExclusionRadius;
    if (far) chosen.push_back(u);
  }
  return chosen;
}

}  // namespace bayes_parts

}  // namespace demcal
