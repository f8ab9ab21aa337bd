#include "problem.hpp"

#include <fmt/format.h>
#include <toml++/toml.h>

#include <algorithm>
#include <cmath>
#include <filesystem>

#include "option_table.hpp"
#include "run_outputs.hpp"

namespace demcal {

Parameter parse_parameter(const std::string& flag) {
  std::vector<std::string> parts;
  size_t start = 0;
  for (size_t i = 0; i <= flag.size(); ++i)
    if (i == flag.size() || flag[i] == ':') parts.push_back(flag.substr(start, i - start)), start = i + 1;
  const std::string usage = "--param " + flag + ": expected name:lower:upper[:log], e.g. material.friction_deg:10:45";
  if (parts.size() < 3 || parts.size() > 4 || parts[0].empty()) throw SpecError(usage);
  Parameter p;
  p.name = parts[0];
  char* end = nullptr;
  p.lower = std::strtod(parts[1].c_str(), &end);
  if (*end != '\0' || parts[1].empty()) throw SpecError(usage);
  p.upper = std::strtod(parts[2].c_str(), &end);
  if (*end != '\0' || parts[2].empty()) throw SpecError(usage);
  if (parts.size() == 4) {
    if (parts[3] != "log" && parts[3] != "linear") throw SpecError(usage + " (scale is log or linear)");
    p.log_scale = parts[3] == "log";
  }
  return p;
}

CalibrationMethod parse_calibration_method(const std::string& text, const std::string& where) {
  if (text == "bayes") return CalibrationMethod::bayes;
  if (text == "least-squares") return CalibrationMethod::least_squares;
  throw SpecError(where + ": expected \"bayes\" or \"least-squares\"");
}

namespace {

void read_parameters(CalibrationTable& c, const KeyValue& v) {
  for (const toml::node& item : *v.value.as_array()) {
    const toml::table& e = *item.as_table();
    for (auto&& [k, x] : e)
      if (k != "name" && k != "lower" && k != "upper" && k != "scale")
        throw SpecError(v.where + ": unknown parameter key '" + std::string(k.str()) + "' (known: name, lower, upper, scale)");
    const auto name = e["name"].value<std::string>();
    const auto lo = e["lower"].value<double>(), hi = e["upper"].value<double>();
    const std::string scale = e["scale"].value_or(std::string("linear"));
    if (!name || !lo || !hi || (scale != "linear" && scale != "log"))
      throw SpecError(v.where + ": each parameter needs name, lower, upper and optionally scale = \"linear\" or \"log\", e.g. "
                      "{ name = \"material.friction_deg\", lower = 10.0, upper = 45.0 }");
    c.parameters.push_back({*name, *lo, *hi, scale == "log"});
  }
}

void read_targets(CalibrationTable& c, const KeyValue& v) {
  const std::filesystem::path folder = std::filesystem::path(v.spec_path).parent_path();
  for (const toml::node& item : *v.value.as_array()) {
    const toml::table& e = *item.as_table();
    const auto file = e["file"].value<std::string>();
    const auto pa = e["confining_pa"].value<double>();
    if (!file || !pa) throw SpecError(v.where + ": each target needs file and confining_pa");
    for (auto&& [tk, tv] : e)
      if (tk != "file" && tk != "confining_pa" && tk != "void_ratio" && tk != "relative_density")
        throw SpecError(v.where + ": unknown target key '" + std::string(tk.str()) +
                        "' (known: file, confining_pa, void_ratio, relative_density)");
    const std::filesystem::path f(*file);
    LabCurve target = read_lab_curve((f.is_absolute() ? f : folder / f).string(), *pa);
    const toml::node* e0 = e.get("void_ratio");
    const toml::node* dr = e.get("relative_density");
    if (e0 && dr) throw SpecError(v.where + ": a target gives void_ratio or relative_density, not both");
    if (e0 || dr) {
      const auto x = (e0 ? e0 : dr)->value<double>();
      if (!x) throw SpecError(v.where + ": " + (e0 ? "void_ratio" : "relative_density") + " must be a number");
      set_target_state(target, fmt::format("{}={:.17g}", e0 ? "e0" : "relative_density", *x), v.where);
    }
    c.targets.push_back(std::move(target));
  }
}

constexpr double inf = INFINITY;

// Every key of [calibration]; flags of `demcal calibrate` win over them, item by item.
const OptionKey<CalibrationTable> kCalibrationKeys[] = {
    {{"calibration", "parameters", KeyKind::table_list, nullptr, 0, 0, false, false,
      "{ name = \"section.key\", lower = L, upper = U, scale = \"linear\" or \"log\" } per tuned spec key (not given: --param)"},
     nullptr, read_parameters},
    {{"calibration", "targets", KeyKind::table_list, nullptr, 0, 0, false, false,
      "{ file = \"lab.csv\" (relative to the spec), confining_pa = P } per lab curve, and optionally the test's own state at the "
      "start of shearing, void_ratio = E or relative_density = DR (each target's runs are compacted to it) (not given: --target)"},
     nullptr, read_targets},
    {{"calibration", "method", KeyKind::text, "\"bayes\"", 0, 0, false, false, "how to calibrate (--method wins)", "bayes|least-squares"},
     nullptr, [](CalibrationTable& c, const KeyValue& v) { c.method = parse_calibration_method(*v.value.value<std::string>(), v.where); }},
    {{"calibration", "seeds", KeyKind::integer, "3", 1, 1e6, false, false, "least squares: replicas per evaluation (the same seeds every time)"},
     nullptr, [](CalibrationTable& c, const KeyValue& v) { c.seeds = static_cast<int>(*v.value.value<double>()); }},
    {{"calibration", "replicates", KeyKind::integer, "20", 1, 1e6, false, false, "bayes: runs at the box centre that measure the packing noise"},
     nullptr, [](CalibrationTable& c, const KeyValue& v) { c.replicates = static_cast<int>(*v.value.value<double>()); }},
    {{"calibration", "budget", KeyKind::integer, "60", 1, 1e9, false, false,
      "simulations at most; with bayes only when given (otherwise the design, the rounds and the batches set the runs)"},
     nullptr,
     [](CalibrationTable& c, const KeyValue& v) {
       c.budget = static_cast<long>(*v.value.value<double>());
       c.budget_given = v.given;
     }},
    {{"calibration", "target_replicas", KeyKind::number, "1", 1, inf, false, false, "how many specimens or runs each target is the mean of"},
     &CalibrationTable::target_replicas},
};

}  // namespace

std::string describe_calibration_keys() { return describe_option_table<CalibrationTable>(kCalibrationKeys); }

std::string calibration_key_default(const std::string& key) { return option_default<CalibrationTable>(kCalibrationKeys, key); }

CalibrationTable load_calibration_table(const std::string& spec_path) {
  return load_option_table<CalibrationTable>(spec_path, kCalibrationKeys);
}

double to_unit(const Parameter& p, double x) {
  return p.log_scale ? std::log(x / p.lower) / std::log(p.upper / p.lower) : (x - p.lower) / (p.upper - p.lower);
}
double from_unit(const Parameter& p, double u) {
  u = std::clamp(u, 0.0, 1.0);
  return p.log_scale ? p.lower * std::pow(p.upper / p.lower, u) : p.lower + u * (p.upper - p.lower);
}

namespace {
std::string value_text(double x) { return fmt::format("{:.17g}", x); }

}  // namespace

std::vector<Override> target_overrides(const CalibrationProblem& pr, const std::vector<double>& x, const LabCurve& target) {
  std::vector<Override> o = pr.overrides;
  for (size_t i = 0; i < pr.parameters.size(); ++i) o.push_back({pr.parameters[i].name, value_text(x[i])});
  o.push_back({"triaxial.confining_pa", value_text(target.confining_pa)});
  // A target with its own state is compacted at the friction that reaches it (resolved before any run).
  if (!std::isnan(target.resolved_compaction_friction_deg))
    o.push_back({"triaxial.compaction_friction_deg", value_text(target.resolved_compaction_friction_deg)});
  // Shear a little past the last lab point, so that every point has a simulated neighbour after it.
  o.push_back({"triaxial.final_axial_strain", value_text(std::min(0.6, target.axial_strain.back() + 0.005))});
  return o;
}

ReplicaTask target_task(const CalibrationProblem& pr, const std::vector<double>& x, const LabCurve& target, uint64_t seed,
                        const std::string& label) {
  if (!target.shear_box) {
    std::vector<Override> o = target_overrides(pr, x, target);
    o.erase(std::remove_if(o.begin(), o.end(), [](const Override& v) { return v.key.rfind("shear_box.", 0) == 0; }), o.end());
    return {load_spec(pr.spec_path, o), seed, label, std::nullopt, ""};
  }
  std::vector<Override> spec_overrides, all = pr.overrides;
  for (size_t i = 0; i < pr.parameters.size(); ++i) all.push_back({pr.parameters[i].name, value_text(x[i])});
  for (const Override& o : all)
    if (o.key.rfind("shear_box.", 0) != 0) spec_overrides.push_back(o);
  all.push_back({"shear_box.normal_stress_pa", value_text(target.confining_pa)});
  const ShearBoxOptions given = load_shear_box_options(pr.spec_path, all);
  // One curve step past the last lab displacement, so that every point has a simulated neighbour after it.
  all.push_back({"shear_box.final_shear_strain", value_text(target.axial_strain.back() / given.length_m + given.curve_shear_strain_step)});
  ReplicaTask t{load_spec(pr.spec_path, spec_overrides), seed, label, load_shear_box_options(pr.spec_path, all), ""};
  t.command = "demcal shear-box " + pr.spec_path + " --seed " + std::to_string(seed);
  for (const Override& o : all) t.command += " --set " + o.key + "=" + o.value;
  return t;
}

double at_strain(const std::vector<CurveRow>& c, int column, double eps) {
  if (c.empty()) return NAN;
  if (eps <= c.front().axial_strain) return curve_value(c.front(), column);
  for (size_t k = 1; k < c.size(); ++k)
    if (c[k].axial_strain >= eps) {
      const double t = (eps - c[k - 1].axial_strain) / (c[k].axial_strain - c[k - 1].axial_strain);
      return curve_value(c[k - 1], column) + t * (curve_value(c[k], column) - curve_value(c[k - 1], column));
    }
  return curve_value(c.back(), column);
}

std::vector<double> curve_at_strains(const std::vector<CurveRow>& curve, int column, const std::vector<double>& strains) {
  std::vector<double> v;
  for (double eps : strains) v.push_back(at_strain(curve, column, eps));
  return v;
}

std::vector<double> shear_at_displacements(const std::vector<ShearRow>& c, double ShearRow::*member, const std::vector<double>& xs) {
  std::vector<double> v;
  for (double x : xs) {
    if (c.empty()) {
      v.push_back(NAN);
      continue;
    }
    size_t k = 1;
    while (k < c.size() && c[k].shear_displacement_m < x) ++k;
    if (x <= c.front().shear_displacement_m) v.push_back(c.front().*member);
    else if (k == c.size()) v.push_back(c.back().*member);
    else {
      const double t = (x - c[k - 1].shear_displacement_m) / (c[k].shear_displacement_m - c[k - 1].shear_displacement_m);
      v.push_back(c[k - 1].*member + t * (c[k].*member - c[k - 1].*member));
    }
  }
  return v;
}

SimulatedSeries simulated_series(const RunFile& file, const LabCurve& lab) {
  SimulatedSeries s;
  if (lab.shear_box) {
    const std::vector<ShearRow> rows = shear_rows(file.shear_box);
    s.q = shear_at_displacements(rows, &ShearRow::shear_stress_pa, lab.axial_strain);
    s.ev = shear_at_displacements(rows, &ShearRow::vertical_displacement_m, lab.axial_strain);
    return s;
  }
  s.q = curve_at_strains(file.curve, col_q_pa, lab.axial_strain);
  s.ev = curve_at_strains(file.curve, col_volumetric_strain, lab.axial_strain);
  if (!lab.broken_bond_fraction.empty()) s.bb = curve_at_strains(file.curve, col_broken_bond_fraction, lab.axial_strain);
  return s;
}

void check_problem(const CalibrationProblem& pr) {
  if (pr.parameters.empty()) throw SpecError(pr.spec_path + ": no parameters to calibrate (give --param or [calibration] parameters)");
  if (pr.targets.empty()) throw SpecError(pr.spec_path + ": no target curves (give --target FILE@CONFINING_PA or [calibration] targets)");
  if (pr.seeds.empty()) throw SpecError(pr.spec_path + ": calibration needs at least one replica seed");
  for (const Parameter& p : pr.parameters) {
    if (!(p.lower < p.upper)) throw SpecError("parameter " + p.name + ": expected lower < upper");
    if (p.log_scale && !(p.lower > 0)) throw SpecError("parameter " + p.name + ": a log scale needs lower > 0");
    const std::string kind = spec_key_kind(p.name);
    if (kind.empty()) throw SpecError("parameter " + p.name + ": no such spec key (see `demcal keys`)");
    if (kind != "number")
      throw SpecError("parameter " + p.name + ": a calibrated parameter must be a real-valued spec key, this one is " +
                      (kind == "integer" ? "an integer" : "a string"));
    if (p.name == "sample.particles" || p.name == "triaxial.confining_pa")
      throw SpecError("parameter " + p.name + ": not a calibratable parameter (it is set by the study or the target)");
  }
  // Both corners of the box must be valid specs: catches unknown keys and bounds outside a key's range.
  for (double corner : {0.0, 1.0}) {
    std::vector<double> x;
    for (const Parameter& p : pr.parameters) x.push_back(from_unit(p, corner));
    for (const LabCurve& t : pr.targets) target_task(pr, x, t, 0, "");
  }
}

std::string problem_identity(const CalibrationProblem& pr) {
  std::string id = pr.spec_path + "\n";
  for (const Override& o : pr.overrides) id += o.key + "=" + o.value + "\n";
  for (const Parameter& p : pr.parameters)
    id += fmt::format("{}:{:.17g}:{:.17g}:{}\n", p.name, p.lower, p.upper, p.log_scale ? "log" : "linear");
  for (const LabCurve& t : pr.targets) {
    id += fmt::format("{}{}@{:.17g}", t.shear_box ? "shear box " : "", t.path, t.confining_pa);
    if (t.void_ratio >= 0) id += fmt::format("@e0={:.17g}", t.void_ratio);
    if (t.relative_density >= 0) id += fmt::format("@relative_density={:.17g}", t.relative_density);
    for (size_t i = 0; i < t.axial_strain.size(); ++i) id += fmt::format(" {:.17g},{:.17g}", t.axial_strain[i], t.q_pa[i]);
    for (double v : t.volumetric_strain) id += fmt::format(" {:.17g}", v);
    if (!t.broken_bond_fraction.empty()) id += " broken";
    for (double v : t.broken_bond_fraction) id += fmt::format(" {:.17g}", v);
    id += "\n";
  }
  return id;
}

}  // namespace demcal
