#pragma once
// A table of number keys that a protocol reads beside the spec ([heap], [shear_box]): one row per
// key with the option it fills, its range and meaning. The spec file's table and `--set
// section.key=value` overrides (which win) are validated against the rows; anything else raises
// SpecError naming the file or flag, the key and what was expected. Used by experiments/ only.
#include <toml++/toml.h>

#include <cmath>
#include <cstdlib>
#include <span>
#include <sstream>
#include <string>
#include <vector>

#include "spec.hpp"

namespace demcal {

template <class Options>
struct NumberKey {
  const char* key;
  double Options::*field;
  double lo, hi;   // (lo, hi], or [lo, hi] when lo_closed; hi may be infinite
  bool lo_closed;
  const char* meaning;
};

template <class Options>
std::string number_key_range(const NumberKey<Options>& k) {
  std::ostringstream out;
  if (std::isfinite(k.hi)) out << "in " << (k.lo_closed ? "[" : "(") << k.lo << ", " << k.hi << "]";
  else out << (k.lo_closed ? ">= " : "> ") << k.lo;
  return out.str();
}

template <class Options>
void set_number_key(Options& o, std::span<const NumberKey<Options>> keys, const std::string& section, const std::string& key,
                    double value, const std::string& where) {
  for (const NumberKey<Options>& k : keys) {
    if (key != k.key) continue;
    const bool above = k.lo_closed ? value >= k.lo : value > k.lo;
    if (!(above && value <= k.hi)) {
      std::ostringstream m;
      m << where << ": expected a number " << number_key_range(k) << " (" << k.meaning << "), got " << value;
      throw SpecError(m.str());
    }
    o.*k.field = value;
    return;
  }
  std::string known;
  for (const NumberKey<Options>& k : keys) known += (known.empty() ? "" : ", ") + std::string(k.key);
  throw SpecError(where + ": unknown key (known in [" + section + "]: " + known + ")");
}

// The defaults, then the spec file's [section], then the overrides of that section.
template <class Options>
Options load_number_table(const std::string& spec_path, const std::string& section, std::span<const NumberKey<Options>> keys,
                          const std::vector<Override>& overrides) {
  Options o;
  toml::table root;
  try {
    root = toml::parse_file(spec_path);
  } catch (const toml::parse_error& e) {
    throw SpecError(spec_path + ": " + std::string(e.description()));
  }
  if (const toml::node* n = root.get(section)) {
    const toml::table* t = n->as_table();
    if (!t) throw SpecError(spec_path + ": '" + section + "' must be a table ([" + section + "])");
    for (auto&& [k, v] : *t) {
      const std::string where = spec_path + ": key '" + section + "." + std::string(k.str()) + "'";
      if (!v.is_number()) throw SpecError(where + ": expected a number");
      set_number_key(o, keys, section, std::string(k.str()), *v.template value<double>(), where);
    }
  }
  const std::string prefix = section + ".";
  for (const Override& ov : overrides) {
    if (ov.key.rfind(prefix, 0) != 0) continue;
    const std::string where = "--set " + ov.key;
    char* end = nullptr;
    const double value = std::strtod(ov.value.c_str(), &end);
    if (ov.value.empty() || *end != '\0') throw SpecError(where + ": expected a number, got '" + ov.value + "'");
    set_number_key(o, keys, section, ov.key.substr(prefix.size()), value, where);
  }
  return o;
}

// One line per key, for `demcal keys`.
template <class Options>
std::string describe_number_table(const std::string& section, std::span<const NumberKey<Options>> keys) {
  std::ostringstream out;
  const Options defaults;
  for (const NumberKey<Options>& k : keys)
    out << section << "." << k.key << "  a number " << number_key_range(k) << "  default " << defaults.*k.field << "  "
        << k.meaning << "\n";
  return out.str();
}

}  // namespace demcal
