// One fuzz target for every reader a user feeds: the first byte picks the reader ('A' to 'F', then
// round again from 'G'), the rest is the file's text. A reader may accept the input or refuse it
// with SpecError (a clear message naming the file); any other exception, a crash, a hang or a
// sanitizer report is a bug. The run messages of MPI and batch mode ('F': a plan's task or a
// worker's result file) refuse with std::runtime_error, and one they accept must encode back to the
// same bytes. Built as a libFuzzer target with clang (DEMCAL_FUZZ=ON, scripts/fuzz.sh) and, with
// any compiler, linked to fuzz_driver.cpp, which replays the seed corpus and a fixed number of
// mutations of it (a ctest).
#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <stdexcept>
#include <fstream>
#include <string>
#include <vector>

#include "calibration.hpp"
#include "clump_template.hpp"
#include "heap.hpp"
#include "study_table.hpp"
#include "lab_curve.hpp"
#include "run_message.hpp"
#include "simulator.hpp"
#include "spec.hpp"

namespace {

std::string scratch_path(const char* ext) {
  static const std::string base = "/tmp/demcal_fuzz_" + std::to_string(static_cast<long>(::getpid()));
  return base + ext;
}

void write_file(const std::string& path, const std::string& text) { std::ofstream(path, std::ios::binary) << text; }

// The last line of a spec input, when it starts with "--set ", is an override (as on the command line).
void fuzz_spec(std::string text) {
  std::vector<demcal::Override> overrides;
  const auto last = text.rfind("\n--set ");
  if (last != std::string::npos) {
    overrides.push_back(demcal::parse_override(text.substr(last + 7)));
    text.resize(last);
  }
  demcal::allow_simulator_commands(false);  // a [simulator] table the fuzzer writes names commands it must not run
  demcal::parse_spec(text, "<fuzz>", overrides);
}

// A task or result that decodes must be the message its encoder would write: nothing dropped,
// nothing invented (the bits a worker computed are the bits stored).
void fuzz_run_message(const std::string& text) {
  const std::vector<char> bytes(text.begin(), text.end());
  try {
    if (demcal::encode_task(demcal::decode_task(bytes)) != bytes) std::abort();
  } catch (const std::runtime_error&) {
  }
  try {
    if (demcal::encode_result(demcal::decode_result(bytes)) != bytes) std::abort();
  } catch (const std::runtime_error&) {
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size == 0) return 0;
  const std::string text(reinterpret_cast<const char*>(data) + 1, size - 1);
  try {
    switch ((data[0] + 256 - 'A') % 6) {
      case 0:
        fuzz_spec(text);
        break;
      case 1: {
        const std::string path = scratch_path(".csv");
        write_file(path, text);
        demcal::read_lab_curve(path, 50e3);
        break;
      }
      case 2: {
        const std::string path = scratch_path(".csv");
        write_file(path, text);
        demcal::read_clump_template(path);
        break;
      }
      case 3: {  // the study tables: [study], [heap], [calibration]
        const std::string path = scratch_path(".toml");
        write_file(path, text);
        demcal::load_study_defaults(path);
        demcal::load_heap_options(path, {});
        demcal::load_calibration_table(path);
        break;
      }
      case 4:  // command-line items: --param, --target, --set
        demcal::parse_parameter(text);
        demcal::parse_override(text);
        break;
      case 5:
        fuzz_run_message(text);
        break;
    }
  } catch (const demcal::SpecError&) {
    // a clear refusal: what a bad input should get
  }
  return 0;
}
