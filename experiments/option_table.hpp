#pragma once
// A table that a command reads beside the spec ([study], [calibration], [heap], [shear_box]): one
// row per key (schema.hpp) with the option it fills. The spec file's table, then `--set
// section.key=value` overrides (which win), are checked against the rows and every key not given
// takes its row's default; anything else raises SpecError naming the file or flag, the key and what
// was expected.
#include <span>
#include <string>
#include <vector>

#include "schema.hpp"
#include "spec.hpp"

namespace demcal {

// One value handed to a row's reader.
struct KeyValue {
  const toml::node& value;
  std::string where;      // "<spec>: key 'section.key'" or "--set section.key", for messages
  std::string spec_path;  // file names in the table are relative to its folder
  bool given;             // false: the row's default
};

template <class Options>
struct OptionKey {
  KeySchema schema;
  double Options::*number = nullptr;                   // a number key: the member it fills
  void (*read)(Options&, const KeyValue&) = nullptr;   // any other key: how it fills the options
};

// The spec file's [section] table (none: empty); an empty spec_path reads no file (every default).
toml::table read_spec_section(const std::string& spec_path, const std::string& section);
// "a, b, c": the rows' keys, for messages.
template <class Options>
std::string option_keys_text(std::span<const OptionKey<Options>> rows) {
  std::string out;
  for (const OptionKey<Options>& k : rows) out += (out.empty() ? "" : ", ") + std::string(k.schema.key);
  return out;
}

template <class Options>
Options load_option_table(const std::string& spec_path, std::span<const OptionKey<Options>> rows,
                          const std::vector<Override>& overrides = {}) {
  const std::string section = rows.front().schema.section;
  toml::table table = read_spec_section(spec_path, section);
  std::vector<std::string> where(rows.size());
  auto row_of = [&](const std::string& key, const std::string& at) -> size_t {
    for (size_t k = 0; k < rows.size(); ++k)
      if (key == rows[k].schema.key) return k;
    throw SpecError(at + ": unknown key (known in [" + section + "]: " + option_keys_text(rows) + ")");
  };
  for (auto&& [k, v] : table) {
    const std::string key(k.str()), at = spec_path + ": key '" + section + "." + key + "'";
    where[row_of(key, at)] = at;
  }
  const std::string prefix = section + ".";
  for (const Override& o : overrides) {
    if (o.key.rfind(prefix, 0) != 0) continue;
    const std::string key = o.key.substr(prefix.size()), at = "--set " + o.key;
    where[row_of(key, at)] = at;
    table.insert_or_assign(key, *override_value(o.value).get("v"));
  }
  Options options;
  for (size_t k = 0; k < rows.size(); ++k) {
    const KeySchema& row = rows[k].schema;
    const bool given = table.contains(row.key);
    if (!given && !row.fallback) continue;
    const toml::table fallback = given ? toml::table{} : toml::parse(std::string("v = ") + row.fallback);
    const toml::node& value = given ? *table.get(row.key) : *fallback.get("v");
    check_value(row, value, given ? where[k] : "the default of " + prefix + row.key);
    if (rows[k].number) options.*rows[k].number = *value.template value<double>();
    else rows[k].read(options, {value, where[k], spec_path, given});
  }
  return options;
}

// One line per key, for `demcal keys`.
template <class Options>
std::string describe_option_table(std::span<const OptionKey<Options>> rows) {
  std::string out;
  for (const OptionKey<Options>& k : rows) out += describe_key(k.schema) + "\n";
  return out;
}

// A row's default as its help text shows it: "3", "\"bayes\"".
template <class Options>
std::string option_default(std::span<const OptionKey<Options>> rows, const std::string& key) {
  for (const OptionKey<Options>& k : rows)
    if (key == k.schema.key) return k.schema.fallback ? k.schema.fallback : "none";
  throw std::logic_error("option_default: no key " + key);
}

}  // namespace demcal
