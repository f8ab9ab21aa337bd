#include "spec.hpp"

#include <filesystem>

#include "clump_template.hpp"
#include "option_table.hpp"
#include "schema.hpp"
#include "simulator.hpp"
#include "spec_rules.hpp"

#include <cmath>
#include <deque>
#include <fstream>
#include <iomanip>
#include <map>
#include <mutex>
#include <set>
#include <sstream>
#include <toml++/toml.h>

namespace demcal {

namespace {

// A row of the triaxial schema: the key (schema.hpp) and the TriaxialSpec member it fills.
struct KeyRule : KeySchema {
  void (*set)(TriaxialSpec& spec, const toml::node& value);  // where it goes; null when read specially
  // A contact-law parameter (contact_law.hpp's registry): the ContactLaw member it fills, in
  // TriaxialSpec::material or, for [fouling], the fines' own FoulingSpec::material.
  double ContactLaw::*law_member = nullptr;
  bool fines = false;
};

void assign(double& field, const toml::node& v) { field = *v.value<double>(); }
void assign(long& field, const toml::node& v) { field = static_cast<long>(*v.value<double>()); }
void assign(int& field, const toml::node& v) { field = static_cast<int>(*v.value<double>()); }
void assign(std::string& field, const toml::node& v) { field = *v.value<std::string>(); }
void assign(std::vector<std::string>& field, const toml::node& v) {
  for (const toml::node& x : *v.as_array()) field.push_back(*x.value<std::string>());
}
// The table row's setter: copies a validated value into its TriaxialSpec member.
#define FIELD(member) [](TriaxialSpec& s, const toml::node& v) { assign(s.member, v); }

constexpr double inf = INFINITY;

// The schema: every key a triaxial spec may hold, with the TriaxialSpec member it fills. `demcal
// keys` and the README list it.
const KeyRule kRules[] = {
    {{"sample", "particles", KeyKind::integer, nullptr, 10, 5e6, false, false, "number of grains"}, FIELD(particles)},
    {{"sample", "shape", KeyKind::text, "\"sphere\"", 0, 0, false, false, "grain shape", "sphere|clump"}, FIELD(shape)},
    {{"sample", "clump_template", KeyKind::text, "\"\"", 0, 0, false, false, "shape = \"clump\": a CSV of x_m, y_m, z_m, radius_m (relative to the spec) or a template name in experiments/shapes/; several, comma-separated, make a library that each grain draws from (sample.clump_choice)"}, nullptr},
    {{"sample", "clump_choice", KeyKind::text, "\"random\"", 0, 0, false, false, "a library of templates: random gives each grain one at random, nearest_size the one whose own equal-volume diameter is nearest the grain's (a library made at sieve sizes)", "random|nearest_size"}, FIELD(clump_choice)},
    {{"sample", "clump_placement", KeyKind::text, "\"replace\"", 0, 0, false, false, "shape = \"clump\": replace puts each clump where a cloud sphere of its volume was (McDowell & Li; neighbours may overlap at first), insert gives each clump a non-overlapping sphere that bounds it", "replace|insert"}, FIELD(clump_placement)},
    {{"sample", "diameter_m", KeyKind::number, nullptr, 0, inf, true, false, "mean diameter of the coarse (or only) fraction, m; required unless sample.grading is set, which gives it (its D50 by mass)"}, FIELD(sizes.diameter_m)},
    {{"sample", "grading", KeyKind::grading, "[]", 0, 0, false, false, "instead of diameter_m +- diameter_spread: sieve diameters (m, ascending) and the mass fraction passing each (0 at the first, 1 at the last), e.g. [[0.0132, 0.0], [0.0265, 0.3], [0.053, 1.0]]; log-linear between sieves"}, nullptr},
    {{"sample", "diameter_spread", KeyKind::number, "0.0", 0, 1, false, true, "diameters uniform in diameter_m * (1 +- spread)"}, FIELD(sizes.spread)},
    {{"sample", "density_kg_m3", KeyKind::number, nullptr, 0, inf, true, false, "grain density, kg/m3"}, FIELD(density_kg_m3)},
    {{"sample", "initial_solid_fraction", KeyKind::number, "0.3", 0.01, 0.45, false, false, "solid fraction of the loose cloud"}, FIELD(initial_solid_fraction)},
    {{"sample", "height_ratio", KeyKind::number, "1.0", 0.25, 4, false, false, "triaxial cell: height over width of the square prism the cloud fills (1: a cube; 2: the aspect of a 300 x 600 mm cylinder); isotropic compression moves it by up to about 10 %, with the servo's speed, and a run warns beyond 5 %", nullptr, true}, FIELD(height_ratio)},
    {{"sample", "fine_diameter_m", KeyKind::number, "0.0", 0, inf, false, false, "binary mixture: mean diameter of the fine fraction, m"}, FIELD(sizes.fine_diameter_m)},
    {{"sample", "fine_diameter_spread", KeyKind::number, "0.0", 0, 1, false, true, "fine diameters uniform in fine_diameter_m * (1 +- spread)"}, FIELD(sizes.fine_spread)},
    {{"sample", "fine_mass_fraction", KeyKind::number, "0.0", 0, 1, false, false, "mass fraction of the fine grains (0: the coarse grains alone; 1: the fine ones alone)"}, FIELD(sizes.fine_mass_fraction)},
    {{"material", "law", KeyKind::text, "\"linear\"", 0, 0, false, false, "contact law (`demcal keys` lists what each reads)"}, FIELD(law)},
    {{"material", "friction_deg", KeyKind::number, nullptr, 0, 90, false, false, "interparticle friction angle during shearing, degrees"}, FIELD(friction_deg)},
    {{"material", "damping", KeyKind::number, "0.2", 0, 1, false, true, "Cundall non-viscous damping coefficient"}, FIELD(damping)},
    {{"material", "rolling_convention", KeyKind::text, "\"relative\"", 0, 0, false, false, "rolling resistance, with either law: relative (kr = rolling_stiffness * ks * R1 R2 with the law's own ks at the contact, limit rolling_friction * Fn * min(R1, R2), particle pairs only: YADE's CohFrictMat) or yade_mindlin (kr = rolling_stiffness_nm_per_rad, limit rolling_friction * Fn * (R1 + R2)/2, walls included: YADE's MindlinPhys krot, eta with includeMoment)", "relative|yade_mindlin"}, FIELD(rolling_convention)},
    {{"material", "rolling_stiffness", KeyKind::number, "0.0", 0, 1, false, false, "rolling_convention \"relative\": rolling spring kr = value * ks * R1 R2 (YADE alphaKr); 0 = no rolling resistance"}, FIELD(rolling_stiffness)},
    {{"material", "rolling_stiffness_nm_per_rad", KeyKind::number, "0.0", 0, inf, false, false, "rolling_convention \"yade_mindlin\": the rolling spring kr itself, N m/rad (YADE krot); 0 = no rolling resistance"}, FIELD(rolling_stiffness_nm_per_rad)},
    {{"material", "rolling_friction", KeyKind::number, "0.0", 0, 2, false, false, "rolling moment limit eta: |M| <= eta * Fn * min(R1, R2) (relative; YADE etaRoll) or eta * Fn * (R1 + R2)/2 (yade_mindlin; YADE eta); 0 = no rolling resistance"}, FIELD(rolling_friction)},
    {{"triaxial", "confining_pa", KeyKind::number, nullptr, 0, inf, true, false, "confining stress sigma3, Pa"}, FIELD(confining_pa)},
    {{"triaxial", "compaction_friction_deg", KeyKind::number, "=material.friction_deg", 0, 90, false, false, "friction during isotropic compression, degrees"}, FIELD(compaction_friction_deg)},
    {{"triaxial", "compaction_rolling_friction", KeyKind::number, "=material.rolling_friction", 0, 2, false, false, "rolling moment limit eta during isotropic compression"}, FIELD(compaction_rolling_friction)},
    {{"triaxial", "strain_rate_per_s", KeyKind::number, nullptr, 0, inf, true, false, "axial (true) strain rate, 1/s"}, FIELD(strain_rate_per_s)},
    {{"triaxial", "final_axial_strain", KeyKind::number, nullptr, 0, 0.6, true, false, "axial strain at which shearing stops"}, FIELD(final_axial_strain)},
    {{"triaxial", "relative_density", KeyKind::number, "0.0", 0, 1, false, false, "0: compact at compaction_friction_deg; Dr > 0 (a fraction): `demcal sweep` (and calibrate-density) finds the compaction friction that gives Dr = (e_max - e)/(e_max - e_min) over the point's seeds, as Kumara et al. did, and runs at it", nullptr, true}, FIELD(relative_density)},
    {{"triaxial", "rate_reference_particles", KeyKind::integer, "0", 0, 5e6, false, false, "0: strain_rate_per_s at every size; N0 > 0: strain_rate_per_s is the rate at N0 particles and a sample of N shears at rate (N0/N)^(1/3), the same wall speed (Jimenez's N_b^(1/3) scaling)", nullptr, true}, nullptr},
    {{"triaxial", "stability_criterion", KeyKind::number, "0.001", 0, 1, true, false, "unbalanced-force ratio that ends isotropic compression"}, FIELD(stability_criterion)},
    {{"triaxial", "stress_tolerance", KeyKind::number, "0.01", 0, 0.5, true, false, "relative tolerance on every wall stress to end compression"}, FIELD(stress_tolerance)},
    {{"triaxial", "check_interval_steps", KeyKind::integer, "200", 1, 1e6, false, false, "steps between compression checks"}, FIELD(check_interval_steps)},
    {{"triaxial", "curve_strain_step", KeyKind::number, "0.0025", 0, 0.1, true, false, "axial strain between curve rows"}, FIELD(curve_strain_step)},
    {{"triaxial", "max_compression_steps", KeyKind::integer, "0", 0, 1e9, false, false, "give up compression after this many steps (0 = automatic)"}, FIELD(max_compression_steps)},
    {{"fouling", "vci", KeyKind::number, "0.0", 0, 1, false, false, "void contaminant index: fines' total volume (at fouling.porosity) over the voids of the compressed skeleton, inserted before shearing; 0 = clean"}, FIELD(fouling.vci)},
    {{"fouling", "size_ratio", KeyKind::number, "10.0", 1, inf, true, false, "D_b/D_f: sample.diameter_m over the fines' mean diameter (Jimenez: 10; below ~6.5 fines jam the pore throats)"}, FIELD(fouling.size_ratio)},
    {{"fouling", "diameter_spread", KeyKind::number, "0.0", 0, 1, false, true, "fines' diameters uniform in D_f (1 +- spread)"}, FIELD(fouling.diameter_spread)},
    {{"fouling", "porosity", KeyKind::number, "0.36", 0, 1, true, true, "porosity n_f of the fines that converts VCI into a count: N_f = VCI V_void (1 - n_f) / v_f (Jimenez Fig. 1: 0.36)"}, FIELD(fouling.porosity)},
    {{"fouling", "placement", KeyKind::text, "\"uniform\"", 0, 0, false, false, "uniform: anywhere in the voids; bottom: the voids filled from the bottom (z) wall up to VCI x H, the bilayer of Eq. 5", "uniform|bottom"}, FIELD(fouling.placement)},
    {{"fouling", "insertion_radius_factor", KeyKind::number, "1.0", 0.3, 1, false, false, "fines inserted at this fraction of their radius, then grown to full size (below 1 reaches VCIs that direct insertion cannot)"}, FIELD(fouling.insertion_radius_factor)},
    {{"fouling", "growth_steps", KeyKind::integer, "5000", 1, 1e8, false, false, "steps over which inserted fines grow to full size (with insertion_radius_factor < 1)"}, FIELD(fouling.growth_steps)},
    {{"fouling", "density_scale", KeyKind::number, "1.0", 1, 1e6, false, false, "fines' density x this: mass scaling that lengthens the time step by its square root (opt-in; (D_b/D_f)^2 keeps the fines' inertial number at the ballast's)"}, FIELD(fouling.density_scale)},
    {{"fouling", "friction_deg", KeyKind::number, "=material.friction_deg", 0, 90, false, false, "the fines' own friction angle, degrees (a pair takes the smaller of its two)"}, FIELD(fouling.friction_deg)},
    {{"fouling", "density_kg_m3", KeyKind::number, "=sample.density_kg_m3", 0, inf, true, false, "the fines' own grain density, kg/m3 (before density_scale)"}, FIELD(fouling.density_kg_m3)},
    {{"servo", "max_wall_speed_m_s", KeyKind::number, "1.0", 0, inf, true, false, "servo speed cap (YADE max_vel), m/s"}, FIELD(servo.max_wall_speed_m_s)},
    {{"servo", "stress_damping", KeyKind::number, "0.25", 0, 1, false, true, "servo smoothing (YADE stressDamping)"}, FIELD(servo.stress_damping)},
    {{"servo", "strain_damping", KeyKind::number, "0.99", 0, 1, false, true, "strain-rate wall smoothing (YADE strainDamping)"}, FIELD(servo.strain_damping)},
    {{"servo", "stiffness_update_interval", KeyKind::integer, "10", 1, 1e6, false, false, "steps between wall stiffness updates"}, FIELD(servo.stiffness_update_interval)},
    {{"bonds", "normal_stiffness_pa_m", KeyKind::number, "1.8e13", 0, inf, true, false, "asperity parallel bond: normal stiffness per area, Pa/m (McDowell & Li)"}, FIELD(bonds.normal_stiffness_pa_m)},
    {{"bonds", "shear_stiffness_pa_m", KeyKind::number, "=bonds.normal_stiffness_pa_m", 0, inf, true, false, "asperity parallel bond: shear stiffness per area, Pa/m"}, FIELD(bonds.shear_stiffness_pa_m)},
    {{"bonds", "normal_strength_pa", KeyKind::number, "5e7", 0, inf, true, false, "asperity parallel bond: tensile strength on the rim, Pa"}, FIELD(bonds.normal_strength_pa)},
    {{"bonds", "shear_strength_pa", KeyKind::number, "=bonds.normal_strength_pa", 0, inf, true, false, "asperity parallel bond: shear strength on the rim, Pa"}, FIELD(bonds.shear_strength_pa)},
    {{"bonds", "radius_factor", KeyKind::number, "1.0", 0, 1, true, false, "asperity parallel bond radius = factor * min(R1, R2)"}, FIELD(bonds.radius_factor)},
    {{"simulator", "command", KeyKind::text, "\"\"", 0, 0, false, false, "an external engine's command that runs this triaxial test instead of demcal's engine, run in the spec's folder: {spec} (the spec after overrides, TOML), {spec_json} (the same as JSON), {seed}, {key} (the run key), {threads}, and {out}, the folder it writes curve.csv (the columns of `demcal fields`) and summary.json into; empty: demcal's engine"}, FIELD(simulator.command)},
    {{"simulator", "timeout_s", KeyKind::number, "3600", 0, 1e7, true, false, "a run of the external engine that takes longer is killed and is a failed run, s"}, FIELD(simulator.timeout_s)},
    {{"simulator", "version_command", KeyKind::text, "\"\"", 0, 0, false, false, "prints the engine's version, whose first line enters the run key; empty: the command's first word with --version"}, FIELD(simulator.version_command)},
    {{"simulator", "files", KeyKind::text_list, "[]", 0, 0, false, false, "files whose content enters the run key beside those the command names (relative to the spec), e.g. the modules a script imports"}, FIELD(simulator.files)},
    {{"numerics", "timestep_factor", KeyKind::number, "0.5", 0, 1, true, false, "dt = factor * the law's critical estimate (linear: PWaveTimeStep; hertz_mindlin: Rayleigh time step)"}, FIELD(timestep_factor)},
    {{"numerics", "verlet_skin_factor", KeyKind::number, "0.1", 0, 2, true, false, "Verlet skin as a fraction of the mean diameter"}, FIELD(verlet_skin_factor)},
};

// kRules with the contact laws' parameters (declared once, in contact_laws.cpp) after material.law,
// and the fines' own values of them after fouling.density_scale (defaulting to the ballast's).
const std::vector<KeyRule>& rules() {
  static const std::vector<KeyRule> all = [] {
    static std::deque<std::string> text;  // the rows' generated defaults and meanings, at stable addresses
    auto keep = [](std::string t) { return text.emplace_back(std::move(t)).c_str(); };
    std::vector<KeyRule> out;
    std::string law_names;
    for (const ContactLawInfo& l : contact_laws()) law_names += std::string(law_names.empty() ? "" : "|") + l.name;
    for (const KeyRule& r : kRules) {
      out.push_back(r);
      const std::string at = std::string(r.section) + "." + r.key;
      if (at == "material.law") out.back().choices = keep(law_names);
      if (at != "material.law" && at != "fouling.density_scale") continue;
      const bool fines = at == "fouling.density_scale";
      for (const SharedLawParameter& p : shared_law_parameters()) {
        const ContactLawParameter& q = p.row;
        KeyRule row{{fines ? "fouling" : "material", q.key, KeyKind::number, fines ? keep(std::string("=material.") + q.key) : q.fallback,
                     q.lo, q.hi, q.lo_open, q.hi_open, fines ? keep("the fines' own value (" + p.meaning + ")") : keep(p.meaning)},
                    nullptr};
        row.law_member = q.member;
        row.fines = fines;
        out.push_back(row);
      }
    }
    return out;
  }();
  return all;
}

const KeyRule* find_rule(const std::string& section, const std::string& key) {
  for (const KeyRule& r : rules())
    if (section == r.section && key == r.key) return &r;
  return nullptr;
}

std::string known_keys(const std::string& section) {
  std::string out;
  for (const KeyRule& r : rules())
    if (section == r.section) out += (out.empty() ? "" : ", ") + std::string(r.key);
  return out;
}

bool is_known_section(const std::string& section) {
  for (const KeyRule& r : rules())
    if (section == r.section) return true;
  return false;
}

// "[sample], [material], ..., [calibration], [study], [heap]": every section a spec may hold.
std::string known_sections() {
  std::string out;
  auto add = [&](const std::string& s) {
    if (out.find("[" + s + "]") == std::string::npos) out += (out.empty() ? "[" : ", [") + s + "]";
  };
  for (const KeyRule& r : rules()) add(r.section);
  for (const char* f : kOptionSections) add(f);
  return out;
}

// Sections that other commands read (option_table.hpp), passed through untouched here.
bool is_foreign_section(const std::string& section) {
  for (const char* f : kOptionSections)
    if (section == f) return true;
  return false;
}

toml::table parse_toml(const std::string& text, const std::string& source) {
  try {
    return toml::parse(text, source);
  } catch (const toml::parse_error& e) {
    std::ostringstream m;
    m << source << ":" << e.source().begin.line << ":" << e.source().begin.column
      << ": not valid TOML: " << e.description();
    throw SpecError(m.str());
  }
}

void apply_override(toml::table& root, const Override& o, const std::string& source) {
  const auto dot = o.key.find('.');
  if (dot == std::string::npos)
    throw SpecError("--set " + o.key + "=" + o.value + ": expected section.key=value, e.g. material.friction_deg=25");
  const std::string section = o.key.substr(0, dot), key = o.key.substr(dot + 1);
  if (!find_rule(section, key))
    throw SpecError("--set " + o.key + ": unknown key for " + source + " (known in [" + section + "]: " +
                    (is_known_section(section) ? known_keys(section) : std::string("no such section")) + ")");
  const toml::table parsed = override_value(o.value);
  if (!root.contains(section)) root.insert(section, toml::table{});
  toml::table* t = root[section].as_table();
  if (!t) throw SpecError(source + ": '" + section + "' must be a table");
  t->insert_or_assign(key, *parsed.get("v"));
}

// sample.grading: an array of [diameter_m, passing] pairs, diameters ascending and positive, the
// fraction passing non-decreasing from 0 at the first sieve to 1 at the last; empty is no grading.
std::vector<std::pair<double, double>> read_grading(const toml::node& value, const std::string& where) {
  const toml::array* rows = value.as_array();
  if (!rows) throw SpecError(where + ": expected an array of [diameter_m, passing] pairs, got " + toml_type_name(value));
  std::vector<std::pair<double, double>> out;
  for (size_t k = 0; k < rows->size(); ++k) {
    const toml::array* pair = (*rows)[k].as_array();
    const std::string at = where + " row " + std::to_string(k + 1);
    if (!pair || pair->size() != 2 || !(*pair)[0].is_number() || !(*pair)[1].is_number())
      throw SpecError(at + ": expected [diameter_m, mass fraction passing], two numbers");
    const double d = *(*pair)[0].value<double>(), passing = *(*pair)[1].value<double>();
    if (!(d > 0)) throw SpecError(at + ": expected a sieve diameter > 0 m, got " + std::to_string(d));
    if (!(passing >= 0 && passing <= 1)) throw SpecError(at + ": expected a fraction passing in [0, 1], got " + std::to_string(passing));
    if (!out.empty() && !(d > out.back().first)) throw SpecError(at + ": expected sieve diameters in ascending order");
    if (!out.empty() && passing < out.back().second) throw SpecError(at + ": expected the fraction passing not to fall");
    out.emplace_back(d, passing);
  }
  if (out.empty()) return out;
  if (out.size() < 2 || out.front().second != 0.0 || out.back().second != 1.0)
    throw SpecError(where + ": expected at least two sieves, 0 passing the first (nothing finer) and 1 passing the last");
  return out;
}

// The grading's D50 by mass, log-linear between sieves as sample_radii draws it.
double grading_d50(const std::vector<std::pair<double, double>>& g) {
  for (size_t k = 0; k + 1 < g.size(); ++k)
    if (g[k + 1].second >= 0.5) {
      const double t = g[k + 1].second > g[k].second ? (0.5 - g[k].second) / (g[k + 1].second - g[k].second) : 0.0;
      return g[k].first * std::pow(g[k + 1].first / g[k].first, t);
    }
  return g.back().first;
}

// Checks every key of the file against the schema and fills defaults in.
void validate(toml::table& root, const std::string& source) {
  for (auto&& [k, node] : root) {
    const std::string section(k.str());
    if (is_foreign_section(section)) continue;
    if (!is_known_section(section))
      throw SpecError(source + ": unknown section or key '" + section + "' (expected " + known_sections() + ")");
    const toml::table* t = node.as_table();
    if (!t) throw SpecError(source + ": '" + section + "' must be a table ([" + section + "])");
    for (auto&& [kk, value] : *t) {
      const std::string key(kk.str());
      const KeyRule* r = find_rule(section, key);
      if (!r)
        throw SpecError(source + ": unknown key '" + section + "." + key + "' (known in [" + section + "]: " +
                        known_keys(section) + ")");
      const std::string where = source + ": key '" + section + "." + key + "'";
      if (r->kind == KeyKind::grading) read_grading(value, where);
      else check_value(*r, value, where);
    }
  }
  for (const KeyRule& r : rules()) {
    toml::table* t = root[r.section].as_table();
    if (t && t->contains(r.key)) continue;
    if (!r.fallback)
      throw SpecError(source + ": missing required key '" + std::string(r.section) + "." + r.key + "' (expected " +
                      range_text(r) + ": " + r.meaning + ")");
    if (!t) {
      root.insert(r.section, toml::table{});
      t = root[r.section].as_table();
    }
    if (r.fallback[0] != '=') {
      toml::table v = toml::parse(std::string("v = ") + r.fallback);
      t->insert(r.key, *v.get("v"));
    }
  }
  // Numbers are stored as floats, so that 30 and 30.0 give the same canonical text (and run key).
  for (const KeyRule& r : rules()) {
    if (r.kind != KeyKind::number) continue;
    toml::table* t = root[r.section].as_table();
    if (t && t->contains(r.key) && (*t)[r.key].is_integer()) t->insert_or_assign(r.key, *(*t)[r.key].value<double>());
  }
  // Defaults that copy another key, once every plain key is in place.
  for (const KeyRule& r : rules()) {
    if (!r.fallback || r.fallback[0] != '=') continue;
    toml::table* t = root[r.section].as_table();
    if (t->contains(r.key)) continue;
    const std::string other = r.fallback + 1;
    const auto dot = other.find('.');
    t->insert(r.key, *root[other.substr(0, dot)][other.substr(dot + 1)].node());
  }
}

std::string text(const toml::table& root, const char* section, const char* key) {
  return *root[section][key].value<std::string>();
}

// A template's mass properties take a voxel integration (most of a second for 40 spheres), and a
// calibration or sweep reads its spec again at every point: computed once per geometry and process.
ClumpMassProperties mass_properties_of(const ClumpTemplate& t) {
  std::ostringstream key;
  key.precision(17);
  for (size_t k = 0; k < t.radius_m.size(); ++k)
    key << t.centre_m[k].x << ',' << t.centre_m[k].y << ',' << t.centre_m[k].z << ',' << t.radius_m[k] << ','
        << (t.asperity_host.empty() ? -1 : t.asperity_host[k]) << ';';
  static std::mutex guard;
  static std::map<std::string, ClumpMassProperties> known;
  {
    const std::lock_guard<std::mutex> lock(guard);
    if (const auto it = known.find(key.str()); it != known.end()) return it->second;
  }
  const ClumpMassProperties p = union_mass_properties(t);
  const std::lock_guard<std::mutex> lock(guard);
  return known.emplace(key.str(), p).first->second;
}

}  // namespace

Override parse_override(const std::string& s) {
  const auto eq = s.find('=');
  if (eq == std::string::npos || eq == 0)
    throw SpecError("--set " + s + ": expected section.key=value, e.g. material.friction_deg=25");
  return {s.substr(0, eq), s.substr(eq + 1)};
}

TriaxialSpec parse_spec(const std::string& toml_text, const std::string& source, const std::vector<Override>& overrides) {
  toml::table root = parse_toml(toml_text, source);
  for (const Override& o : overrides) apply_override(root, o, source);
  const bool bonds_given = root.contains("bonds");
  const bool placement_given = root["sample"]["clump_placement"].node() != nullptr;
  const bool choice_given = root["sample"]["clump_choice"].node() != nullptr;
  // A grading sets the sizes: diameter_m becomes its D50 by mass (for the fines' size ratio and the
  // reports), and the uniform range's keys may not be set beside it.
  std::vector<std::pair<double, double>> grading;
  if (const toml::node* g = root["sample"]["grading"].node()) {
    grading = read_grading(*g, source + ": key 'sample.grading'");
    if (!grading.empty()) {
      for (const char* other : {"diameter_m", "diameter_spread"})
        if (root["sample"][other].node())
          throw SpecError(source + ": key 'sample." + other + "': set beside sample.grading, which gives the sizes (set one of them)");
      root["sample"].as_table()->insert("diameter_m", grading_d50(grading));
    }
  }
  std::set<std::string> given_material, given_fouling;
  if (const toml::table* m = root["material"].as_table())
    for (auto&& [k, v] : *m) given_material.insert(std::string(k.str()));
  if (const toml::table* f = root["fouling"].as_table())
    for (auto&& [k, v] : *f) given_fouling.insert(std::string(k.str()));
  validate(root, source);

  TriaxialSpec s;
  s.source = source;
  for (const KeyRule& r : rules()) {
    if (r.set) r.set(s, *root[r.section][r.key].node());
    if (!r.law_member) continue;
    // A named reference: GCC 12 drops the store through (c ? a : b).*member.
    ContactLaw& law = r.fines ? s.fouling.material : s.material;
    law.*r.law_member = *root[r.section][r.key].value<double>();
  }
  s.sizes.grading = grading;
  if (grading.empty()) {
    root["sample"].as_table()->erase("grading");  // no grading: the canonical text and run keys it had
  } else {
    root["sample"].as_table()->erase("diameter_spread");
    if (s.sizes.fine_mass_fraction > 0)
      throw SpecError(source + ": key 'sample.fine_mass_fraction': a binary mixture beside sample.grading (give the whole "
                      "grading instead)");
  }

  // Checks that involve more than one key.
  const std::string clump_name = text(root, "sample", "clump_template");
  if (s.shape == "sphere" && !clump_name.empty())
    throw SpecError(source + ": key 'sample.clump_template': set, but sample.shape is \"sphere\" (use shape = \"clump\")");
  if (s.shape == "sphere") {
    if (placement_given)
      throw SpecError(source + ": key 'sample.clump_placement': set, but sample.shape is \"sphere\" (use shape = \"clump\")");
    root["sample"].as_table()->erase("clump_placement");  // sphere specs keep their canonical text and run keys
  }
  if (s.shape == "clump") {
    if (clump_name.empty())
      throw SpecError(source + ": key 'sample.clump_template': expected a template file or name when sample.shape = \"clump\"");
    std::stringstream names(clump_name);
    for (std::string name; std::getline(names, name, ',');) {
      name.erase(0, name.find_first_not_of(" \t"));
      name.erase(name.find_last_not_of(" \t") + 1);
      if (name.empty())
        throw SpecError(source + ": key 'sample.clump_template': an empty name in the list \"" + clump_name + "\"");
      const std::filesystem::path p(name), beside = std::filesystem::path(source).parent_path() / p;
      try {
        s.clumps.shapes.push_back(find_clump_template(
            p.is_relative() && std::filesystem::is_regular_file(beside) ? beside.string() : name, DEMCAL_SHAPES_DIR));
      } catch (const SpecError& e) {
        throw SpecError(source + ": key 'sample.clump_template': " + e.what());
      }
      s.clumps.properties.push_back(mass_properties_of(s.clumps.shapes.back()));
    }
  }
  if (s.clumps.size() <= 1) {
    if (choice_given)
      throw SpecError(source + ": key 'sample.clump_choice': set, but sample.clump_template names " +
                      (s.clumps.size() ? "one template" : "no template") + " (list several, comma-separated)");
    root["sample"].as_table()->erase("clump_choice");  // one template: the canonical text and run keys it had
  }
  check_contact_law(s, source, given_material, root);
  check_rolling(s, source, given_material, root);
  if (s.sizes.fine_mass_fraction > 0) {
    if (!(s.sizes.fine_diameter_m > 0))
      throw SpecError(source + ": key 'sample.fine_diameter_m': expected a diameter > 0 when sample.fine_mass_fraction > 0");
    if (s.sizes.fine_diameter_m >= s.sizes.diameter_m)
      throw SpecError(source + ": key 'sample.fine_diameter_m': expected less than sample.diameter_m (the coarse fraction)");
    const size_t nf = fine_count(s.sizes, static_cast<size_t>(s.particles));
    if (s.sizes.fine_mass_fraction < 1 && (nf == 0 || nf >= static_cast<size_t>(s.particles)))
      throw SpecError(source + ": key 'sample.particles': too few grains to hold both fractions at this mass fraction");
  }

  size_t asperity_spheres = 0;
  for (const ClumpTemplate& t : s.clumps.shapes) asperity_spheres += asperity_count(t);
  if (asperity_spheres > 0 && !contact_law_info(s.contact_law).asperity_bonds)
    throw SpecError(source + ": key 'material.law': \"" + s.law + "\" does not carry asperity bonds (the clump template has " +
                    "an asperity column); use law = \"linear\" or a template without asperities");

  // [bonds] belongs to grains with asperities: elsewhere it is an error to set, and its defaults stay
  // out of the canonical text so that specs without asperities keep their run keys.
  const bool asperities = asperity_spheres > 0;
  if (!asperities) {
    if (bonds_given)
      throw SpecError(source + ": section [bonds]: set, but the grains have no asperities (use a clump template with an asperity column)");
    root.erase("bonds");
  }

  check_fouling(s, source);
  check_fines_material(s, source, given_fouling, root);
  if (s.fouling.enabled() && s.rolling == RollingConvention::yade_mindlin && s.rolling_stiffness_nm_per_rad > 0)
    throw SpecError(source + ": keys 'fouling.vci', 'material.rolling_convention': the constant rolling spring of \"yade_mindlin\" "
                    "is set for the ballast's grains and would be far too stiff for fines fouling.size_ratio times smaller; "
                    "use rolling_convention = \"relative\", whose kr follows each contact");
  // Rate scaling with the cell: the cell's side grows as N^(1/3), so the rate at N that keeps the
  // reference size's wall speed is rate (N0/N)^(1/3).
  const long rate_reference = static_cast<long>(*root["triaxial"]["rate_reference_particles"].value<double>());
  if (rate_reference > 0)
    s.strain_rate_per_s *= std::cbrt(static_cast<double>(rate_reference) / static_cast<double>(s.particles));
  // Keys added after runs were stored (the rate reference, a relative-density target, which a study
  // resolves into a compaction friction before any run, the cell's height ratio) stay out of the
  // canonical text at their defaults, so that those runs keep their keys.
  for (const KeyRule& r : rules())
    if (r.kept_out_at_default &&
        *root[r.section][r.key].value<double>() == *toml::parse(std::string("v = ") + r.fallback)["v"].value<double>())
      root[r.section].as_table()->erase(r.key);
  // A clean sample keeps the canonical text (and run keys) it had before [fouling] existed; VCI 0
  // is that clean run, whatever else [fouling] says.
  if (!s.fouling.enabled()) root.erase("fouling");

  // Runs of demcal's own engine keep the canonical text they had before [simulator] existed.
  if (!s.simulator.enabled()) root.erase("simulator");
  if (s.simulator.enabled()) {
    const std::filesystem::path folder = std::filesystem::path(source).parent_path();
    s.simulator.folder = (folder.empty() ? std::filesystem::current_path() : std::filesystem::absolute(folder)).lexically_normal().string();
  }

  std::ostringstream canonical;
  canonical << root;
  s.canonical_toml = canonical.str();
  // The engine's version and its scripts' content are part of the experiment.
  if (s.simulator.enabled()) s.canonical_toml += simulator_identity(s.simulator, source);
  // The template's geometry is part of the experiment: a changed file is a different run.
  for (const ClumpTemplate& t : s.clumps.shapes) {
    std::ostringstream g;
    g.precision(17);
    g << "\n# clump template geometry (x_m, y_m, z_m, radius_m" << (asperities ? ", asperity host" : "") << "):";
    for (size_t k = 0; k < t.radius_m.size(); ++k) {
      g << " " << t.centre_m[k].x << "," << t.centre_m[k].y << "," << t.centre_m[k].z << "," << t.radius_m[k];
      if (asperities) g << "," << (t.asperity_host.empty() ? -1 : t.asperity_host[k]);
      g << ";";
    }
    s.canonical_toml += g.str() + "\n";
  }
  return s;
}

namespace {
std::string read_spec_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw SpecError(path + ": cannot open the spec file (missing or unreadable)");
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}
}  // namespace

TriaxialSpec load_spec(const std::string& path, const std::vector<Override>& overrides) {
  return parse_spec(read_spec_file(path), path, overrides);
}

toml::table read_spec_section(const std::string& spec_path, const std::string& section) {
  if (spec_path.empty()) return {};
  const toml::table root = parse_toml(read_spec_file(spec_path), spec_path);
  const toml::node* n = root.get(section);
  if (!n) return {};
  if (!n->is_table()) throw SpecError(spec_path + ": '" + section + "' must be a table ([" + section + "])");
  return *n->as_table();
}

std::string spec_key_kind(const std::string& dotted) {
  const auto dot = dotted.find('.');
  if (dot == std::string::npos) return "";
  const KeyRule* r = find_rule(dotted.substr(0, dot), dotted.substr(dot + 1));
  if (!r) return "";
  return r->kind == KeyKind::number ? "number" : r->kind == KeyKind::integer ? "integer" : r->kind == KeyKind::grading ? "array" : "string";
}

std::string describe_contact_laws() {
  std::ostringstream s;
  for (const ContactLawInfo& l : contact_laws())
    s << "material.law = \"" << l.name << "\"  reads " << contact_law_keys_text(l) << "; dt = numerics.timestep_factor x " << l.time_step_name
      << (l.rolling_resistance ? "" : "; no rolling resistance") << (l.asperity_bonds ? "" : "; no asperity bonds") << "  "
      << l.summary << "\n";
  return s.str();
}

std::string describe_spec_keys() {
  std::string out;
  for (const KeyRule& r : rules()) out += describe_key(r) + (r.kept_out_at_default ? " (kept out of the run key at its default)" : "") + "\n";
  return out;
}

}  // namespace demcal
