// The packing noise S measured on the replicates, and the emulators fitted on the design.
#include "bayes_parts.hpp"

#include <gsl/gsl_cdf.h>
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <stdexcept>
#include <map>

namespace demcal::bayes_parts {

namespace {
// The floor and the zero check of S's diagonal, shared by both ways of measuring it.
void check_noise_diagonal(const BayesProblem& pr, Eigen::MatrixXd& sample) {
  for (Eigen::Index j = 0; j < sample.rows(); ++j)
    if (static_cast<size_t>(j) < pr.noise_floor_variance.size() && sample(j, j) < pr.noise_floor_variance[j])
      sample(j, j) = pr.noise_floor_variance[j];
  for (Eigen::Index j = 0; j < sample.rows(); ++j)
    if (!(sample(j, j) > 0))
      throw std::runtime_error("the packing noise of " + pr.summary_names[j] +
                               " measured zero over the replicates: are the replicate seeds all the same?");
}

// With control inputs: one emulator per summary kind over (u, x_b), each run at its block's
// conditions; each block's replicates enter as their mean at the box's centre.
std::vector<GaussianProcess> fit_condition_emulators(const BayesProblem& pr, const std::vector<DesignPoint>& design,
                                                     const Noise& noise) {
  const size_t blocks = pr.block_conditions.size(), kinds = pr.observed.size() / blocks;
  std::vector<std::vector<double>> x;
  std::vector<std::vector<double>> y(kinds), nugget(kinds);
  for (const DesignPoint& d : design)
    if (!is_replicate(d.request) && usable(d.result)) {
      const size_t b = static_cast<size_t>(d.request.block);
      x.push_back(with_conditions(d.request.unit, pr.block_conditions[b]));
      for (size_t k = 0; k < kinds; ++k) y[k].push_back(d.result.summaries[k]), nugget[k].push_back(noise.sample(b * kinds + k, b * kinds + k));
    }
  for (size_t b = 0; b < blocks; ++b) {
    if (noise.block_count[b] == 0) continue;
    x.push_back(with_conditions(std::vector<double>(pr.dimension, 0.5), pr.block_conditions[b]));
    for (size_t k = 0; k < kinds; ++k) {
      const size_t j = b * kinds + k;
      y[k].push_back(noise.replicate_mean[j]), nugget[k].push_back(noise.sample(j, j) / noise.block_count[b]);
    }
  }
  std::vector<GaussianProcess> gps;
  for (size_t k = 0; k < kinds; ++k) gps.push_back(GaussianProcess::fit(x, y[k], nugget[k]));
  return gps;
}
}  // namespace

// With control inputs: every replicate run is one block's, at the box's centre; S is pooled within
// the blocks (each about its own mean), the same matrix for every block.
Noise measure_pooled_noise(const BayesProblem& pr, const std::vector<DesignPoint>& replicates) {
  const size_t blocks = pr.block_conditions.size(), p = pr.observed.size(), kinds = p / blocks;
  Noise n;
  n.block_count.assign(blocks, 0);
  n.replicate_mean.assign(p, NAN);
  std::vector<std::vector<const RunResult*>> by_block(blocks);
  for (const DesignPoint& d : replicates)
    if (usable(d.result)) by_block.at(static_cast<size_t>(d.request.block)).push_back(&d.result);
  Eigen::MatrixXd pooled = Eigen::MatrixXd::Zero(kinds, kinds);
  int present = 0;
  for (size_t b = 0; b < blocks; ++b) {
    const auto& runs = by_block[b];
    n.block_count[b] = static_cast<int>(runs.size());
    n.count += static_cast<int>(runs.size());
    if (runs.empty()) continue;
    ++present;
    std::vector<double> mean(kinds, 0.0);
    for (const RunResult* x : runs)
      for (size_t k = 0; k < kinds; ++k) mean[k] += x->summaries[k] / runs.size();
    for (size_t k = 0; k < kinds; ++k) n.replicate_mean[b * kinds + k] = mean[k];
    for (const RunResult* x : runs)
      for (size_t i = 0; i < kinds; ++i)
        for (size_t j = 0; j < kinds; ++j) pooled(i, j) += (x->summaries[i] - mean[i]) * (x->summaries[j] - mean[j]);
  }
  n.sample_dof = n.count - present;
  if (n.sample_dof < kinds + 2)
    throw std::runtime_error(fmt::format("the packing noise cannot be measured: {} of {} replicate runs succeeded over {} targets, "
                                         "{} degrees of freedom where {} are needed",
                                         n.count, replicates.size(), present, n.sample_dof, kinds + 2));
  pooled /= n.sample_dof;
  n.sample = Eigen::MatrixXd::Zero(p, p);
  for (size_t b = 0; b < blocks; ++b) n.sample.block(b * kinds, b * kinds, kinds, kinds) = pooled;
  check_noise_diagonal(pr, n.sample);
  const double inflation = n.sample_dof / (n.sample_dof - kinds - 1.0);
  n.inflation.assign(p, inflation);
  n.dof.assign(p, 0.0);
  n.scale = n.sample * inflation;
  for (size_t b = 0; b < blocks; ++b) {
    std::vector<size_t> idx;
    for (size_t k = 0; k < kinds; ++k) idx.push_back(b * kinds + k);
    n.blocks.push_back(std::move(idx));
    n.block_dof.push_back(0.0);
  }
  return n;
}

Noise measure_noise(const BayesProblem& pr, const std::vector<DesignPoint>& replicates, BayesOptions::NoiseModel model) {
  const size_t p = pr.observed.size();
  std::vector<const RunResult*> ok;
  for (const DesignPoint& d : replicates)
    if (usable(d.result)) ok.push_back(&d.result);
  std::map<int, int> block_size;
  for (int b : pr.summary_block) block_size[b] += 1;
  int largest = 0;
  for (auto& [b, n] : block_size) largest = std::max(largest, n);
  const int r = static_cast<int>(ok.size());
  if (r < largest + 3)
    throw std::runtime_error(fmt::format("the packing noise cannot be measured: {} of {} replicate runs succeeded, {} are needed",
                                         r, replicates.size(), largest + 3));
  Noise n;
  n.count = r;
  n.sample_dof = r - 1;
  n.replicate_mean.assign(p, 0.0);
  for (const RunResult* x : ok)
    for (size_t j = 0; j < p; ++j) n.replicate_mean[j] += x->summaries[j] / r;
  n.sample = Eigen::MatrixXd::Zero(p, p);
  for (size_t i = 0; i < p; ++i)
    for (size_t j = 0; j < p; ++j) {
      if (pr.summary_block[i] != pr.summary_block[j]) continue;
      double s = 0;
      for (const RunResult* x : ok) s += (x->summaries[i] - n.replicate_mean[i]) * (x->summaries[j] - n.replicate_mean[j]);
      n.sample(i, j) = s / (r - 1);
    }
  check_noise_diagonal(pr, n.sample);
  const bool student = model == BayesOptions::NoiseModel::student_t;
  n.inflation.resize(p), n.dof.resize(p);
  n.scale = n.sample;
  for (size_t i = 0; i < p; ++i) {
    const int pb = block_size[pr.summary_block[i]];
    n.inflation[i] = student ? (r - 1.0) / (r - pb) : (r - 1.0) / (r - pb - 2.0);
    n.dof[i] = student ? r - pb : 0.0;
  }
  for (size_t i = 0; i < p; ++i)
    for (size_t j = 0; j < p; ++j) n.scale(i, j) *= n.inflation[i];  // equal within a block
  for (auto& [b, count] : block_size) {
    std::vector<size_t> idx;
    for (size_t i = 0; i < p; ++i)
      if (pr.summary_block[i] == b) idx.push_back(i);
    n.block_dof.push_back(n.dof[idx.front()]);
    n.blocks.push_back(std::move(idx));
  }
  return n;
}

std::vector<GaussianProcess> fit_emulators(const BayesProblem& pr, const std::vector<DesignPoint>& design, const Noise& noise,
                                           const NoiseShape& shape, const Noise* earlier) {
  if (pr.has_conditions()) return fit_condition_emulators(pr, design, noise);
  const size_t p = pr.observed.size();
  std::vector<std::vector<double>> x;
  std::vector<std::vector<double>> y(p);
  std::vector<std::vector<double>> nugget(p);
  for (const DesignPoint& d : design)
    if (!is_replicate(d.request) && usable(d.result)) {
      x.push_back(d.request.unit);
      const double factor = shape.factor(d.request.unit);
      for (size_t j = 0; j < p; ++j) y[j].push_back(d.result.summaries[j]), nugget[j].push_back(noise.sample(j, j) * factor);
    }
  // The replicates enter as their mean, with the noise of a mean.
  for (const Noise* group : {earlier, &noise}) {
    if (!group) continue;
    x.push_back(group->location.empty() ? std::vector<double>(pr.dimension, 0.5) : group->location);
    for (size_t j = 0; j < p; ++j) y[j].push_back(group->replicate_mean[j]), nugget[j].push_back(group->sample(j, j) / group->count);
  }
  std::vector<GaussianProcess> gps;
  for (size_t j = 0; j < p; ++j) gps.push_back(GaussianProcess::fit(x, y[j], nugget[j]));
  return gps;
}

}  // namespace demcal::bayes_parts
