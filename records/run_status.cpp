#include "run_status.hpp"

namespace demcal {

const char* to_string(RunStatus status) {
  switch (status) {
    case RunStatus::ok: return "ok";
    case RunStatus::failed: return "failed";
    case RunStatus::bad_input: return "bad input";
  }
  return "?";
}

std::string Outcome::text() const { return ok() ? "ok" : std::string(to_string(status)) + ": " + reason; }

Outcome Outcome::parse(std::string_view text) {
  if (text == "ok") return {};
  for (RunStatus s : {RunStatus::failed, RunStatus::bad_input}) {
    const std::string prefix = std::string(to_string(s)) + ": ";
    if (text.substr(0, prefix.size()) == prefix) return {s, std::string(text.substr(prefix.size()))};
  }
  return failed(std::string(text));
}

}  // namespace demcal
