#pragma once
// The bytes a run travels in between processes (MPI workers, batch result files): a task (spec
// text, seed, engine threads; for a direct shear run the box's options and the command recorded
// with it) and a finished run (TriaxialResult or ShearBoxResult, or the error that stopped it).
// Doubles travel as their bytes, so a decoded result has the bits the worker computed. No MPI here:
// the format is tested on its own.
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "shear_box.hpp"
#include "triaxial.hpp"

namespace demcal {

struct WireTask {
  std::string spec_toml;    // TriaxialSpec::canonical_toml: what the run key hashes
  std::string spec_source;  // TriaxialSpec::source, against which relative template paths resolve
  uint64_t seed = 0;
  int threads_per_run = 1;
  std::optional<ShearBoxOptions> shear_box;  // a direct shear run (demcal shear-box), else a triaxial one
  std::string command;                       // a shear run's reproducing command, stored in its summary
};

struct WireResult {
  TriaxialResult result;                 // a triaxial task's
  std::optional<ShearBoxResult> shear;   // a shear-box task's (result then unused)
  std::string error;       // an exception in the worker: the run is not stored
  std::string physics_id;  // of the build that simulated it: a run of other physics is never stored
  const Outcome& outcome() const { return shear ? shear->outcome : result.outcome; }
};

std::vector<char> encode_task(const WireTask& task);
WireTask decode_task(const std::vector<char>& bytes);  // std::runtime_error on a short or malformed message
std::vector<char> encode_result(const WireResult& result);
WireResult decode_result(const std::vector<char>& bytes);

// The worker's side of one task: the spec parsed from its text (and checked to give the same
// canonical text, so that a template file missing or different on the worker is an error, not
// another experiment), then the run, stamped with this build's physics id. Never throws.
WireResult run_wire_task(const WireTask& task);

// Empty when the result may be stored by a build of physics_id; else why not (an error in the
// worker, or a worker built with other physics: a cluster whose nodes run different builds).
std::string unusable_result_reason(const WireResult& result, const std::string& physics_id);

}  // namespace demcal
