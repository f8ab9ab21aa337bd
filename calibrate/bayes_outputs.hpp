#pragma once
// What `demcal calibrate --method bayes` writes beside report.md (BAYES.md 4.7): design.csv,
// posterior_samples.csv, posterior_summary.csv, posterior.json, sobol.csv, predictive.csv.
// Parameters in physical units (quantiles map through the scale; mean and sd are of the physical
// draws).
#include <string>
#include <vector>

#include "bayes.hpp"
#include "bayes_dem.hpp"
#include "sobol.hpp"

namespace demcal {

struct PhysicalPosterior {  // per parameter, physical units
  double mean = 0, sd = 0, q05 = 0, q50 = 0, q95 = 0, map = 0;
};
// Mean, sd and 5/50/95 % of draws (map left 0).
PhysicalPosterior draw_summary(const std::vector<double>& draws);
std::vector<PhysicalPosterior> physical_posterior(const CalibrationProblem& problem, const BayesResult& result);

struct SobolTable {
  std::vector<std::string> outputs;       // summary names
  std::vector<SobolIndices> prior, posterior;  // per output
};
// On the emulators' means: over the prior box and over the posterior's marginals.
SobolTable emulator_sobol(const BayesResult& result, size_t base_size, uint64_t seed,
                          const std::vector<std::string>& summary_names);

struct PredictiveBand {  // one target, at its lab strains
  std::vector<double> q05, q50, q95, ev05, ev50, ev95;
  double q_coverage = 0, ev_coverage = NAN;  // fraction of lab points inside the 90 % band
  int runs = 0;
};
// Thinned posterior draws for the predictive runs (evenly spaced through the pooled chains).
std::vector<std::vector<double>> predictive_draws(const BayesResult& result, int count);
std::vector<PredictiveBand> predictive_bands(const CalibrationProblem& problem, const std::vector<DemSimulator::RunCurves>& runs);

std::string design_csv(const CalibrationProblem& problem, const BayesProblem& bp, const BayesResult& result,
                       const DemSimulator& sim);
std::string posterior_samples_csv(const CalibrationProblem& problem, const BayesResult& result);
std::string posterior_summary_csv(const CalibrationProblem& problem, const BayesResult& result, long dem_runs);
std::string sobol_csv(const CalibrationProblem& problem, const SobolTable& sobol);
std::string predictive_csv(const CalibrationProblem& problem, const std::vector<PredictiveBand>& bands);
std::string posterior_json(const CalibrationProblem& problem, const BayesProblem& bp, const BayesOptions& options,
                           const BayesResult& result, long simulations, long dem_runs, const std::vector<PredictiveBand>& bands);

}  // namespace demcal
