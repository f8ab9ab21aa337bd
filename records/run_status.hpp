#pragma once
// How a run ended, as an enum plus its reason (Ceres' TerminationType and ToString are the model):
// callers decide on the enum, never by matching text. The text form "ok", "failed: <reason>",
// "bad input: <reason>" is what summary.json, run.h5, runs.csv and the registry store, and parse()
// reads it back.
#include <string>
#include <string_view>

namespace demcal {

enum class RunStatus {
  ok,
  failed,     // numerical trouble (a blow-up, a servo that did not converge): stored, never retried
  bad_input,  // the spec cannot give a sample that runs: refused before any step, never stored
};
const char* to_string(RunStatus status);  // "ok", "failed", "bad input"

struct Outcome {
  RunStatus status = RunStatus::ok;
  std::string reason;  // empty when ok
  bool ok() const { return status == RunStatus::ok; }
  std::string text() const;
  // The inverse of text(); anything else (text from an unknown writer) counts as failed with that text as reason.
  static Outcome parse(std::string_view text);
  static Outcome failed(std::string reason) { return {RunStatus::failed, std::move(reason)}; }
  static Outcome bad_input(std::string reason) { return {RunStatus::bad_input, std::move(reason)}; }
  bool operator==(const Outcome&) const = default;
};

}  // namespace demcal
