#pragma once
// Snapshots of the contact network while a run shears (engine/fabric.hpp), every strain_step of
// axial strain from zero; reports/fabric_report.hpp writes them.
#include <vector>

#include "fabric.hpp"
#include "triaxial.hpp"

namespace demcal {

struct FabricRecord {
  CurveRow row;  // the curve row the snapshot was taken at
  FabricSnapshot snapshot;
};

class FabricRecorder {
 public:
  FabricRecorder(double strain_step, FabricOptions options) : step_(strain_step), options_(options) {}
  // For run_triaxial: a snapshot at the first row (zero strain) and at the first row past each
  // multiple of strain_step.
  ShearObserver observer();
  const std::vector<FabricRecord>& records() const { return records_; }
  const FabricOptions& options() const { return options_; }

 private:
  double step_;
  FabricOptions options_;
  double next_ = 0;
  std::vector<FabricRecord> records_;
};

// The spheres a spec's fines are (fouling, or the fine fraction of a binary mixture): below the
// geometric mean of the two fractions' mean radii; 0 when the sample has one size fraction.
double fine_radius_threshold_m(const TriaxialSpec& spec);

}  // namespace demcal
