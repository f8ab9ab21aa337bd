#pragma once
// Prediction from a posterior (`demcal predict`): DEM runs at thinned draws of a Bayesian
// calibration's posterior_samples.csv, on targets the calibration did not see (another density, other
// confining stresses), and the 90 % predictive band over each measured curve with the fraction of
// its points inside. The parameters are the CSV's columns between `iteration` and `log_post`.
#include <string>
#include <vector>

#include "bayes_outputs.hpp"
#include "problem.hpp"

namespace demcal {

struct PosteriorDraws {
  std::string path;
  std::vector<std::string> names;                         // parameters: numeric spec keys
  std::vector<std::vector<std::vector<double>>> chains;   // per chain, per draw, physical values
};
// A calibration folder (its posterior_samples.csv) or the CSV itself. SpecError naming the file and
// line: missing file, no parameter columns, a non-numeric cell, chain numbers out of order.
PosteriorDraws read_posterior_samples(const std::string& path);

// count draws evenly spaced through the chains interleaved draw by draw, so that the picks visit
// every chain (the calibration's own predictive runs are picked the same way).
std::vector<std::vector<double>> interleaved_picks(const std::vector<std::vector<std::vector<double>>>& chains, int count);

}  // namespace demcal
