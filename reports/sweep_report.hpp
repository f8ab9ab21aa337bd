#pragma once
// The report of a parameter sweep: report.md with each quantity against the swept key (mean and
// 95 % interval, paired ratio to the first point), the bilayer fit of a fouling.vci sweep, and the
// mean curves of every point; plot data and plots.gp beside it.
#include <string>
#include <vector>

#include "registry.hpp"
#include "sweep.hpp"

namespace demcal {

struct SweepInfo {
  std::string command;
  std::string spec_path;
  std::string physics_id;
  std::string db_path;
  std::vector<SweepAxis> axes;
  int seeds = 0;
  bool paired = true;
};

// points.csv, runs.csv, report.md and its plots into dir. Throws std::runtime_error when gnuplot
// fails or is missing.
void write_sweep_outputs(const std::string& dir, const SweepInfo& info, const std::vector<SweepRun>& runs,
                         const Registry& registry);

}  // namespace demcal
