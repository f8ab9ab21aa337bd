#pragma once
// A calibrated parameter's verdict, the reasons beside it (as Ceres keeps a termination type and its
// message): decisions read the verdict, and the text is made from these, never read back.
#include <string>
#include <vector>

namespace demcal {

enum class Verdict { identified, not_identified, not_converged };

struct Identification {
  std::string not_converged;       // why the calibration has not settled, or empty
  std::string not_identified;      // why the data do not pin the parameter down, or empty
  std::vector<std::string> notes;  // other findings: a bound, the chains, the posterior's shape

  Verdict verdict() const {
    return !not_converged.empty() ? Verdict::not_converged : !not_identified.empty() ? Verdict::not_identified : Verdict::identified;
  }
  bool identified() const { return verdict() == Verdict::identified; }
  const char* name() const {
    return verdict() == Verdict::not_converged ? "not converged" : verdict() == Verdict::not_identified ? "not identified" : "identified";
  }
  // Why the verdict, after its name: "<why>" or "<why not converged>; not identified: <why>"; empty
  // when identified.
  std::string reasons() const {
    if (not_converged.empty()) return not_identified;
    return not_identified.empty() ? not_converged : not_converged + "; not identified: " + not_identified;
  }
  std::string notes_text() const {
    std::string t;
    for (const std::string& n : notes) t += (t.empty() ? "" : "; ") + n;
    return t;
  }
  // "identified", "not identified: <why>" or "not converged: <why>[; not identified: <why>]", then
  // the notes, joined by "; ".
  std::string text() const {
    std::string t = name();
    if (const std::string r = reasons(); !r.empty()) t += ": " + r;
    if (!notes.empty()) t += "; " + notes_text();
    return t;
  }
};

}  // namespace demcal
