#pragma once
// An external DEM engine as the simulator of the triaxial test ([simulator] in the spec): demcal
// writes, per run, a folder holding the spec after overrides (spec.toml, and spec.json, the same
// as JSON), the seed and the run key (run.json), runs the spec's command in the spec's own folder,
// and reads back the folder's curve.csv (the columns of `demcal fields`; axial_strain, q_pa and
// volumetric_strain required, the stresses filled in from sigma3 = confining_pa when missing, the
// rest NaN) and summary.json (optional; its "e0" read, else the curve's first void ratio). A command
// that exits non-zero, outlives timeout_s or writes a malformed curve gives a failed run whose
// reason holds the last lines of its stderr, never an exception.
//
// The run key holds the [simulator] table, the engine's version (version_command's first line)
// and the content hash of every file the command names (and of `files`), so a changed script or
// engine is never served an old run.
#include <cstdint>
#include <string>

#include "spec.hpp"
#include "triaxial.hpp"

namespace demcal {

// Text from an untrusted source (the fuzzer's) must not start the commands a spec names: with
// commands not allowed, simulator_identity runs no version command (it says so in its text). Allowed
// unless a process says otherwise.
void allow_simulator_commands(bool allowed);

// What a spec's [simulator] resolves to, appended to its canonical text as comments.
// SpecError naming [simulator] when the version command fails or a listed file is missing.
std::string simulator_identity(const SimulatorSpec& simulator, const std::string& spec_source);

// One triaxial run by the external engine. run_key names the run in run.json; threads is passed
// as {threads}.
TriaxialResult run_external_triaxial(const TriaxialSpec& spec, uint64_t seed, const std::string& run_key, int threads);

// The triaxial test on the spec's simulator: the external engine when [simulator] names one (the
// progress and the observer then unused), else demcal's (run_triaxial). What every run path calls.
TriaxialResult simulate_triaxial(const TriaxialSpec& spec, uint64_t seed, const std::string& run_key, const ProgressFn& progress = {},
                                 int threads_per_run = 1, const ShearObserver& observer = {});

}  // namespace demcal
