#pragma once
// The files of a run's contact-network snapshots (experiments/fabric_recorder.hpp) in its folder:
//   fabric.csv              one row per snapshot: stresses (walls and Love-Weber), contact counts
//                           by kind, coordination, the anisotropies and the stress-force-fabric q/p;
//   fabric_rose.csv         per snapshot the equal-solid-angle histogram of contact normals;
//   force_distribution.csv  per snapshot the distribution of f_n / <f_n>;
//   fabric.gp, anisotropy.svg, rose.svg, forces.svg (gnuplot).
#include <string>
#include <utility>
#include <vector>

#include "fabric_recorder.hpp"

namespace demcal {

// fabric.csv's columns, for run.h5's /fabric group (name, one value per snapshot).
std::vector<std::pair<std::string, std::vector<double>>> fabric_columns(const std::vector<FabricRecord>& records);

// Writes the CSVs (atomically) and, when plots, the gnuplot script and its SVGs; returns the files.
std::vector<std::string> write_fabric_outputs(const std::string& dir, const FabricRecorder& recorder, bool plots);

}  // namespace demcal
