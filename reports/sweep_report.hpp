#pragma once
// The report of a parameter sweep: report.md with each quantity against the swept key (mean and
// 95 % interval, paired ratio to the first point), the bilayer fit of a fouling.vci sweep, and the
// mean curves of every point; plot data and plots.gp beside it.
#include <string>
#include <vector>

#include "registry.hpp"
#include "sweep.hpp"

namespace demcal {

// A point whose spec set triaxial.relative_density: the compaction friction found for it over the
// point's seeds (calibrate-density's search), which its runs were compacted at.
struct SweepDensity {
  size_t point = 0;
  double relative_density = 0;  // the target
  SampleStats e_min, e_max;     // at phi_iso = 0 and 90 degrees
  double target_void_ratio = 0;
  double phi_iso_deg = 0;
  SampleStats e_reached;        // at phi_iso_deg, over the same seeds
  int compressions = 0, reused = 0;
};

struct SweepInfo {
  std::string command;
  std::string spec_path;
  std::string physics_id;
  std::string db_path;
  std::vector<SweepAxis> axes;
  int seeds = 0;
  bool paired = true;
  std::vector<SweepDensity> densities;  // empty unless the spec set triaxial.relative_density
};

// points.csv, runs.csv (density.csv with relative-density targets), report.md and its plots into dir. Throws std::runtime_error when gnuplot
// fails or is missing.
void write_sweep_outputs(const std::string& dir, const SweepInfo& info, const std::vector<SweepRun>& runs,
                         const Registry& registry);

}  // namespace demcal
