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
  // "identified", "not identified: <why>" or "not converged: <why>[; not identified: <why>]", then
  // the notes, joined by "; ".
  std::string text() const {
    std::string t = not_converged.empty() ? "" : "not converged: " + not_converged;
    if (!not_identified.empty()) t += (t.empty() ? "" : "; ") + ("not identified: " + not_identified);
    if (t.empty()) t = "identified";
    for (const std::string& n : notes) t += "; " + n;
    return t;
  }
};

}  // namespace demcal
