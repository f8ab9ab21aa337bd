#pragma once
// One row per key a spec file may hold: the triaxial spec's sections (spec.cpp) and the tables that
// a command reads beside them ([study], [calibration], [heap], [shear_box]; option_table.hpp). Each
// row gives the key's type, range, fixed choices, default and meaning once; the parsers check values
// against it, and `demcal keys`, the CLI help and the reference docs print it.
#include <toml++/toml.h>

#include <string>

namespace demcal {

enum class KeyKind {
  number,
  integer,
  text,
  grading,       // an array of [diameter_m, passing] pairs (sample.grading, read by spec.cpp)
  integer_list,  // a non-empty array of integers, each in the row's range
  text_list,     // an array of strings, each among the row's choices when it has them
  table_list,    // an array of tables whose keys the row's reader checks
};

struct KeySchema {
  const char* section;
  const char* key;
  KeyKind kind;
  // The default as TOML text; "=section.key" copies that key; nullptr: required in the triaxial
  // spec, not given in an option table (the command then decides, as the meaning says).
  const char* fallback;
  double lo = 0, hi = 0;  // a number's or integer's range (of each element of an integer_list)
  bool lo_open = false, hi_open = false;
  const char* meaning = "";
  const char* choices = nullptr;     // a text's (or text_list element's) only values, "a|b|c"
  bool kept_out_at_default = false;  // at its default the key stays out of the canonical text and run key
};

// The sections of a spec file that commands read beside the triaxial spec, in `demcal keys` order.
inline constexpr const char* kOptionSections[] = {"study", "heap", "shear_box", "calibration"};

// "a number in [0, 1)", "one of \"sphere\", \"clump\"", "an array of integers >= 10", ...
std::string range_text(const KeySchema& row);
// "required", "default 0.5", "default: the value of material.friction_deg", "not given by default".
std::string default_text(const KeySchema& row);
// "section.key  range  default  meaning", the line `demcal keys` prints.
std::string describe_key(const KeySchema& row);
// The value's type name as a message shows it ("integer", "float", "string", ...).
std::string toml_type_name(const toml::node& value);
// Checks a value against its row (type, integrality, range, choices; a grading is read by spec.cpp);
// SpecError "<where>: expected ..., got ..." otherwise.
void check_value(const KeySchema& row, const toml::node& value, const std::string& where);
// The value of a --set override as TOML (25, 1.5e7, true, "text"); a bare word is a string.
toml::table override_value(const std::string& text);

}  // namespace demcal
