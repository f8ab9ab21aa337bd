#pragma once
// Model comparison (`demcal compare-models`): model variants (a spec, a law, a set of --set values),
// each calibrated on the same tests (`demcal calibrate --method bayes`) and predicted on the same
// held-out tests (`demcal predict`), scored on what they did not see. Per variant: the calibration's
// own fit check (p at the MAP, each summary's standardised misfit there), and on the held-out tests
// the 90 % band's coverage of the measured q and eps_v points and the interval score of that band
// (Gneiting and Raftery 2007: width + (2 / alpha) x the distance by which a point falls outside,
// alpha = 0.1; q's divided by the test's measured q_peak, eps_v's in strain), so that a narrow band
// that misses scores worse than a wide one that holds. Variants are ranked by the mean of their two
// ranks (q's score, eps_v's), ties by q's score.
#include <string>
#include <vector>

namespace demcal {

struct ModelVariant {
  std::string name;
  std::string calibration_dir;  // holds posterior.json
  std::string prediction_dir;   // holds predictive.csv
};
// "NAME=CALIBRATION_DIR,PREDICTION_DIR"; SpecError otherwise.
ModelVariant parse_model_variant(const std::string& flag);

struct SummaryMisfit {
  std::string name;
  double z = 0;  // (lab - emulated at the MAP) / sqrt(emulator variance + the likelihood's noise variance)
};

struct HeldOutScore {
  std::string target;
  double confining_pa = 0;
  int points = 0;
  double q_coverage = 0, ev_coverage = 0;    // fraction of the test's points inside the 90 % band (ev: NaN without eps_v)
  double q_score = 0, ev_score = 0;          // mean interval score over the points (q: / lab q_peak; ev: strain)
  double q_peak_error = 0;                   // the band median's q_peak over the lab's, less 1
  double ev_end_error = 0;                   // the band median's last eps_v less the lab's (strain)
};

struct VariantScore {
  ModelVariant variant;
  double fit_p = 1;
  bool model_error = false, converged = false;
  long dem_runs = 0;
  std::vector<SummaryMisfit> misfits;
  std::vector<HeldOutScore> tests;
  double q_coverage = 0, ev_coverage = 0;  // pooled over every held-out point
  double q_score = 0, ev_score = 0;        // mean over the held-out tests
  double mean_rank = 0;
  int rank = 0;                            // 1: the variant the held-out tests prefer
};

constexpr double kMisfitZ = 3;  // a summary farther than this from the emulated model is a misfit

// Reads every variant's files and ranks them (best first). SpecError naming the file: a missing
// posterior.json or predictive.csv, a malformed one, or variants predicted on different tests
// (scores of different tests do not compare).
std::vector<VariantScore> compare_models(const std::vector<ModelVariant>& variants);

// The interval score of one central (1 - alpha) interval [low, high] for an observation y.
double interval_score(double low, double high, double y, double alpha);

}  // namespace demcal
