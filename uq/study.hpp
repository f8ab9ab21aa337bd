#pragma once
// Study tables: per-run rows, per-quantity (and per-N) statistics, the critical cell size.
// File formats follow DESIGN.md: runs.csv, stats.csv / cov.csv, critical.json.
#include <optional>
#include <string>
#include <vector>

#include "registry.hpp"
#include "statistics.hpp"

namespace demcal {

// The scalar results every study tracks, by their summary.json / runs.csv names.
// The run scalars marked study in run_scalars.hpp: e0, q_peak_pa, phi_peak_deg, E0_pa, q_ult_pa, E50_pa.
extern const std::vector<std::string> kStudyQuantities;
std::string study_quantity_names();  // "e0, q_peak_pa, ..."
// Throws std::invalid_argument for a name outside kStudyQuantities.
double scalar_value(const RunScalars& s, const std::string& quantity);

struct QuantityStats {
  long particles = 0;  // N of the group (0 for a single-N replicate)
  std::string quantity;
  SampleStats stats;
};

// Groups runs by particle count (ascending) and summarises every quantity.
std::vector<QuantityStats> study_stats(const std::vector<StoredRun>& runs);

std::string runs_csv(const std::vector<StoredRun>& runs);
// The columns of one run in runs.csv (N, seed, run_key, status, every run scalar, fit_status), and
// a run's row (no newline): shared by every study's runs.csv.
std::string run_csv_columns();
std::string run_csv_row(const StoredRun& run);
// A CSV field, quoted when it needs to be; a number with 10 digits, empty when not finite.
std::string csv_field(const std::string& text);
std::string csv_number(double x);
// stats.csv without the N column, cov.csv with it.
std::string stats_csv(const std::vector<QuantityStats>& stats, bool with_particles);

struct CriticalSize {
  double threshold = 0.05;
  std::vector<std::string> quantities;
  std::vector<std::optional<long>> per_quantity;
  std::optional<long> overall;
};
CriticalSize critical_cell_size(const std::vector<QuantityStats>& stats, const std::vector<std::string>& quantities,
                                double threshold);
std::string critical_json(const CriticalSize& c);

}  // namespace demcal
