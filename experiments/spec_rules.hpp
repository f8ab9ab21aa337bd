#pragma once
// The rules of a spec that span several keys, applied by parse_spec after every key has been read
// and checked against its own range (spec.cpp's schema): which keys a contact law or rolling
// convention reads, what fouling insertion can reach, the fines' own material. Each throws
// SpecError naming the keys and what to change; some drop keys from the canonical text, so that a
// spec that does not use a feature keeps the run key it had before the feature existed.
#include <set>
#include <string>
#include <toml++/toml.h>

#include "spec.hpp"

namespace demcal {

// Any rolling key set above zero (the spring or either limit).
bool rolling_requested(const TriaxialSpec& spec);
// given_material: the [material] keys the spec set itself (before defaults were filled in).
void check_contact_law(TriaxialSpec& spec, const std::string& source, const std::set<std::string>& given_material,
                       toml::table& root);
void check_rolling(TriaxialSpec& spec, const std::string& source, const std::set<std::string>& given_material, toml::table& root);
void check_fouling(const TriaxialSpec& spec, const std::string& source);
// given: the [fouling] keys the spec set itself.
void check_fines_material(const TriaxialSpec& spec, const std::string& source, const std::set<std::string>& given,
                          toml::table& root);

}  // namespace demcal
