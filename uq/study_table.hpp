#pragma once
// The optional [study] table of a spec: defaults for the `demcal cov-study` and `replicate` flags,
// which win over it.
#include <string>
#include <vector>

namespace demcal {

struct StudyDefaults {
  std::vector<long> sizes;               // particle counts (empty: not given)
  int seeds = 0;                         // replicas per size (0: not given)
  double threshold = 0;                  // on cov_ci
  std::vector<std::string> quantities;   // tracked for the critical N
};
// Reads [study] from a spec file (absent keys at their defaults); SpecError names the file and key
// on anything unexpected.
StudyDefaults load_study_defaults(const std::string& spec_path);
// One line per [study] key, for `demcal keys`.
std::string describe_study_keys();
// A key's default as the CLI help shows it ("0.05", "[\"E0_pa\", \"q_ult_pa\"]").
std::string study_key_default(const std::string& key);

}  // namespace demcal
