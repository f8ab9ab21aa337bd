#pragma once
// run.h5 of one run: the curve (one dataset per column under /curve), the run scalars (one
// attribute each of /scalars), the spec text after overrides, the seed, the status, the summary
// JSON and the physics id as attributes of /.
// Plain columns rather than a compound type so that h5py, h5dump and pandas read them directly.
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "run_scalars.hpp"
#include "curve_row.hpp"
#include "run_status.hpp"

namespace demcal {

struct RunFile {
  std::string spec_toml;
  uint64_t seed = 0;
  Outcome outcome;  // attribute "status", as its text
  std::string summary_json;
  std::string physics_id;
  std::vector<CurveRow> curve;
  RunScalars scalars;  // under /scalars, one attribute per run scalar (run_scalars.hpp); NaN when absent
  // `demcal run --fabric`: under /fabric, one dataset per column of fabric.csv (one value per
  // snapshot); empty and absent otherwise. Not stored in the run database's copy.
  std::vector<std::pair<std::string, std::vector<double>>> fabric;
  // A direct shear test (`demcal shear-box`): under /shear_box, one dataset per column of
  // shear_curve.csv; its /curve then holds no rows. Empty and absent for a triaxial run.
  std::vector<std::pair<std::string, std::vector<double>>> shear_box;
};

// Writes path.tmp then renames it over path; throws std::runtime_error naming the file.
void write_run_h5(const std::string& path, const RunFile& run);
// Reads back what write_run_h5 wrote (for tests and reports).
RunFile read_run_h5(const std::string& path);

}  // namespace demcal
