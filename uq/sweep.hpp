#pragma once
// Parameter sweeps (`demcal sweep`): one spec key, or a grid of two, over listed values, every point
// replicated over seeds. Paired by default: every point uses the same seeds, so that a point's run
// and the first point's run of the same seed share their sample (and, for a key read after
// isotropic compression such as fouling.vci, the same compressed skeleton); the ratio to the first
// point is then taken seed by seed and gets a Student-t interval over seeds.
#include <string>
#include <vector>

#include "registry.hpp"
#include "statistics.hpp"

namespace demcal {

// A key that moves with an axis: its i-th value goes with the axis's i-th (Kumara's friction and
// stiffness per sand fraction, Ngo's friction per VCI).
struct LinkedKey {
  std::string key;
  std::vector<std::string> values;  // as many as the axis's
};

struct SweepAxis {
  std::string key;                  // a spec key, "section.key"
  std::vector<std::string> values;  // as given (TOML values)
  std::vector<LinkedKey> linked{};
};

// One run of the sweep: its point (index into the grid) and the run stored for it.
struct SweepRun {
  size_t point = 0;
  StoredRun run;
};

// Point p of a grid: axis 0 varies fastest. values_of(p)[a] is axis a's value.
size_t sweep_point_count(const std::vector<SweepAxis>& axes);
std::vector<std::string> sweep_point_values(const std::vector<SweepAxis>& axes, size_t point);
// Every key = value a point sets: each axis's, then its linked keys', axis by axis.
std::vector<std::pair<std::string, std::string>> sweep_point_settings(const std::vector<SweepAxis>& axes, size_t point);
// The point a ratio is taken to: the first value of axis 0, the same values of the other axes.
size_t sweep_reference_point(const std::vector<SweepAxis>& axes, size_t point);

// The quantities a sweep summarises: the study quantities, then vci and fines.
std::vector<std::string> sweep_quantities();

struct SweepPointStats {
  size_t point = 0;
  std::string quantity;
  SampleStats stats;
  SampleStats ratio;  // paired: of x(point, seed) / x(reference, seed); unpaired: n = 0
};
// For every point and quantity. Failed runs and fits are left out (n counts the rest).
std::vector<SweepPointStats> sweep_stats(const std::vector<SweepAxis>& axes, const std::vector<SweepRun>& runs, bool paired);

std::string sweep_points_csv(const std::vector<SweepAxis>& axes, const std::vector<SweepPointStats>& stats);
std::string sweep_runs_csv(const std::vector<SweepAxis>& axes, const std::vector<SweepRun>& runs);

// The bilayer model of Jimenez et al. (002, Eq. 5): 1/E_eq = VCI/E_b+f + (1 - VCI)/E_b. With the
// ratios r = E_eq/E_b of fouled over clean, 1/r - 1 = c VCI and E_b+f/E_b = 1/(1 + c): a least-squares
// line through the origin (GSL gsl_fit_mul) over every (VCI, r) pair with VCI > 0, and a Student-t
// 95 % interval on c (n - 1 degrees of freedom) carried through the monotone map to E_b+f/E_b.
struct BilayerFit {
  int n = 0;
  double saturated_ratio = NAN;      // E_b+f / E_b
  double ratio_lo = NAN, ratio_hi = NAN;  // 95 %; ratio_hi is +inf when 1 + c may reach 0
  double rmse = NAN;                 // of 1/r - 1
  bool ok = false;
  std::string message;
};
BilayerFit fit_bilayer(const std::vector<double>& vci, const std::vector<double>& ratio);
// E_eq / E_b of Eq. 5 at a VCI, for a saturated ratio E_b+f / E_b.
double bilayer_ratio(double vci, double saturated_ratio);

}  // namespace demcal
