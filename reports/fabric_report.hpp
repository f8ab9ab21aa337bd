#pragma once
// Snapshots of the contact network while a run shears (engine/fabric.hpp), every strain_step of
// axial strain from zero, and their files in a run's folder:
//   fabric.csv              one row per snapshot: stresses (walls and Love-Weber), contact counts
//                           by kind, coordination, the anisotropies and the stress-force-fabric q/p;
//   fabric_rose.csv         per snapshot the equal-solid-angle histogram of contact normals;
//   force_distribution.csv  per snapshot the distribution of f_n / <f_n>;
//   fabric.gp, anisotropy.svg, rose.svg, forces.svg (gnuplot).
#include <string>
#include <utility>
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

// fabric.csv's columns, for run.h5's /fabric group (name, one value per snapshot).
std::vector<std::pair<std::string, std::vector<double>>> fabric_columns(const std::vector<FabricRecord>& records);

// Writes the CSVs (atomically) and, when plots, the gnuplot script and its SVGs; returns the files.
std::vector<std::string> write_fabric_outputs(const std::string& dir, const FabricRecorder& recorder, bool plots);

}  // namespace demcal
