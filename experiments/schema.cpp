#include "schema.hpp"

#include <cmath>
#include <sstream>

#include "spec.hpp"

namespace demcal {

namespace {

std::string choices_text(const char* choices) {
  std::string out;
  std::istringstream list(choices);
  for (std::string c; std::getline(list, c, '|');) out += (out.empty() ? "\"" : ", \"") + c + "\"";
  return out;
}

bool among_choices(const char* choices, const std::string& value) {
  std::istringstream list(choices);
  for (std::string c; std::getline(list, c, '|');)
    if (c == value) return true;
  return false;
}

std::string number_range(const KeySchema& r) {
  std::ostringstream s;
  if (std::isfinite(r.hi)) s << " in " << (r.lo_open ? "(" : "[") << r.lo << ", " << r.hi << (r.hi_open ? ")" : "]");
  else s << (r.lo_open ? " > " : " >= ") << r.lo;
  return s.str();
}

bool in_range(const KeySchema& r, double x) {
  const bool below = r.lo_open ? !(x > r.lo) : !(x >= r.lo);
  const bool above = r.hi_open ? !(x < r.hi) : !(x <= r.hi);
  return !below && !above;
}

std::string render(const toml::node& n) {
  std::ostringstream s;
  if (n.is_string()) s << '"' << *n.value<std::string>() << '"';
  else if (n.is_table()) s << "a table";
  else if (n.is_array()) s << "an array";
  else if (auto d = n.value<double>()) s << *d;
  else s << toml_type_name(n);
  return s.str();
}

}  // namespace

std::string toml_type_name(const toml::node& n) {
  if (n.is_integer()) return "integer";
  if (n.is_floating_point()) return "float";
  if (n.is_string()) return "string";
  if (n.is_boolean()) return "boolean";
  if (n.is_table()) return "table";
  if (n.is_array()) return "array";
  return "other";
}

std::string range_text(const KeySchema& r) {
  switch (r.kind) {
    case KeyKind::number: return "a number" + number_range(r);
    case KeyKind::integer: return "an integer" + number_range(r);
    case KeyKind::text: return r.choices ? "one of " + choices_text(r.choices) : "a string";
    case KeyKind::grading: return "an array of [diameter_m, mass fraction passing] pairs";
    case KeyKind::integer_list: return "an array of integers" + number_range(r);
    case KeyKind::text_list: return r.choices ? "an array of strings among " + choices_text(r.choices) : "an array of strings";
    case KeyKind::table_list: return "an array of tables";
  }
  return "";
}

std::string default_text(const KeySchema& r) {
  if (!r.fallback) {
    for (const char* option_section : kOptionSections)
      if (std::string(option_section) == r.section) return "not given by default";
    return "required";
  }
  if (r.fallback[0] == '=') return std::string("default: the value of ") + (r.fallback + 1);
  return std::string("default ") + r.fallback;
}

std::string describe_key(const KeySchema& r) {
  return std::string(r.section) + "." + r.key + "  " + range_text(r) + "  " + default_text(r) + "  " + r.meaning;
}

void check_value(const KeySchema& r, const toml::node& value, const std::string& where) {
  auto expected = [&](const std::string& got) {
    return SpecError(where + ": expected " + range_text(r) + " (" + r.meaning + "), got " + got);
  };
  auto check_number = [&](const toml::node& v) {
    if (!v.is_number()) throw expected(toml_type_name(v) + " " + render(v));
    const double x = *v.value<double>();
    const bool integral = r.kind == KeyKind::integer || r.kind == KeyKind::integer_list;
    if (integral && std::floor(x) != x) throw SpecError(where + ": expected an integer, got " + render(v));
    if (!in_range(r, x)) throw expected(render(v));
  };
  auto check_text = [&](const toml::node& v) {
    if (!v.is_string()) throw expected(toml_type_name(v) + " " + render(v));
    if (r.choices && !among_choices(r.choices, *v.value<std::string>())) throw expected(render(v));
  };
  switch (r.kind) {
    case KeyKind::number:
    case KeyKind::integer: check_number(value); return;
    case KeyKind::text: check_text(value); return;
    case KeyKind::grading: return;
    case KeyKind::integer_list:
    case KeyKind::text_list:
    case KeyKind::table_list: {
      const toml::array* a = value.as_array();
      if (!a) throw expected(toml_type_name(value) + " " + render(value));
      if (a->empty() && r.kind == KeyKind::integer_list) throw expected("an empty array");
      for (const toml::node& v : *a) {
        if (r.kind == KeyKind::integer_list) check_number(v);
        else if (r.kind == KeyKind::text_list) check_text(v);
        else if (!v.is_table()) throw expected("an array holding " + toml_type_name(v) + " " + render(v));
      }
      return;
    }
  }
}

toml::table override_value(const std::string& text) {
  try {
    return toml::parse("v = " + text);
  } catch (const toml::parse_error&) {
    toml::table bare;
    bare.insert("v", text);  // a bare word is a string
    return bare;
  }
}

}  // namespace demcal
