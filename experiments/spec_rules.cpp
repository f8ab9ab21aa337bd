#include "spec_rules.hpp"

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <sstream>

namespace demcal {

// Any rolling key set above zero (the spring or either limit).
bool rolling_requested(const TriaxialSpec& s) {
  return s.rolling_stiffness > 0 || s.rolling_stiffness_nm_per_rad > 0 || s.rolling_friction > 0 || s.compaction_rolling_friction > 0;
}

// material.law names a row of the contact-law registry; keys another law reads are refused when
// set and kept out of the canonical text, so that linear specs keep their run keys.
// given_material: the [material] keys the spec set itself (before defaults were filled in).
void check_contact_law(TriaxialSpec& s, const std::string& source, const std::set<std::string>& given_material,
                       toml::table& root) {
  const ContactLawInfo* law = find_contact_law(s.law);  // one of the registry's names: the schema's choices
  s.contact_law = law->kind;
  toml::table& material = *root["material"].as_table();
  const std::vector<std::string> reads = contact_law_keys(*law);
  for (const ContactLawInfo& other : contact_laws())
    for (const std::string& key : contact_law_keys(other)) {
      if (std::find(reads.begin(), reads.end(), key) != reads.end()) continue;
      if (given_material.count(key))
        throw SpecError(source + ": key 'material." + key + "': set, but material.law = \"" + s.law +
                        "\" does not read it (it reads " + contact_law_keys_text(*law) + ")");
      material.erase(key);
    }
  if (!law->rolling_resistance && rolling_requested(s))
    throw SpecError(source + ": keys 'material.rolling_*': rolling resistance is not offered with material.law = \"" + s.law +
                    "\"; set rolling_stiffness and rolling_friction to 0");
}

// Each convention reads its own stiffness key; the other one is refused when set. A spec without
// rolling_convention or rolling_stiffness_nm_per_rad keeps the canonical text (and run keys) it had
// before the second convention existed.
void check_rolling(TriaxialSpec& s, const std::string& source, const std::set<std::string>& given_material, toml::table& root) {
  toml::table& material = *root["material"].as_table();
  if (s.rolling_convention == "relative") {
    s.rolling = RollingConvention::relative;
    if (given_material.count("rolling_stiffness_nm_per_rad"))
      throw SpecError(source + ": key 'material.rolling_stiffness_nm_per_rad': set, but material.rolling_convention is "
                      "\"relative\", which reads rolling_stiffness (kr = rolling_stiffness * ks * R1 R2); set rolling_convention = "
                      "\"yade_mindlin\" for a constant kr");
    material.erase("rolling_convention");
    material.erase("rolling_stiffness_nm_per_rad");
  } else {  // "yade_mindlin", the schema's other choice
    s.rolling = RollingConvention::yade_mindlin;
    if (given_material.count("rolling_stiffness"))
      throw SpecError(source + ": key 'material.rolling_stiffness': set, but material.rolling_convention is \"yade_mindlin\", "
                      "which reads rolling_stiffness_nm_per_rad (kr in N m/rad)");
    material.erase("rolling_stiffness");
  }
}

// Direct random insertion jams near a solid fraction of 0.38 in free space and lower in a skeleton's
// narrow voids; these are the fines' solid fractions in the voids that insertion is allowed to aim
// for (measured in docs/validation/jimenez.md, "How far random insertion gets"), at insertion and after growth.
constexpr double kInsertionSolidFractionLimit = 0.20;
constexpr double kGrownSolidFractionLimit = 0.40;

void check_fouling(const TriaxialSpec& s, const std::string& source) {
  const FoulingSpec& f = s.fouling;
  if (!f.enabled()) return;
  if (s.sizes.fine_mass_fraction > 0)
    throw SpecError(source + ": key 'fouling.vci': fouling a binary mixture (sample.fine_mass_fraction > 0) is not supported: "
                    "which fraction is the skeleton would be ambiguous");
  // Fines' solid fraction in the voids they go into: VCI (1 - n_f) spread over all voids, or the
  // voids of the bottom VCI x H filled completely.
  const double in_voids = f.placement == "bottom" ? 1.0 - f.porosity : f.vci * (1.0 - f.porosity);
  const double g3 = f.insertion_radius_factor * f.insertion_radius_factor * f.insertion_radius_factor;
  std::ostringstream m;
  m.precision(3);
  if (in_voids > kGrownSolidFractionLimit) {
    m << source << ": keys 'fouling.vci' = " << f.vci << ", 'fouling.porosity' = " << f.porosity << ", 'fouling.placement' = \""
      << f.placement << "\": the fines would fill " << in_voids << " of the voids they go into, more than the "
      << kGrownSolidFractionLimit << " that inserting and growing them can reach (a random packing of the fines holds about 0.64 "
      << "at most, and only when compacted); ";
    if (f.placement == "bottom")
      m << "bottom placement fills its layer at the fines' own porosity, so raise fouling.porosity to at least "
        << std::fixed << std::setprecision(2) << 1.0 - kGrownSolidFractionLimit << " or use placement = \"uniform\"";
    else
      m << "lower fouling.vci or raise fouling.porosity";
    throw SpecError(m.str());
  }
  if (in_voids * g3 > kInsertionSolidFractionLimit) {
    const double factor = std::cbrt(kInsertionSolidFractionLimit / in_voids);
    m << source << ": keys 'fouling.vci' = " << f.vci << ", 'fouling.insertion_radius_factor' = " << f.insertion_radius_factor
      << ": direct random insertion would have to place fines at a solid fraction of " << in_voids * g3
      << " of the voids, above the " << kInsertionSolidFractionLimit << " it reaches between ballast grains; set "
      << "fouling.insertion_radius_factor <= " << std::floor(factor * 100.0) / 100.0 << " (the fines are inserted small, then grown "
      << "over fouling.growth_steps)";
    throw SpecError(m.str());
  }
}

// The fines' own material: keys the law does not read are refused when set; keys equal to the
// ballast's are dropped from the canonical text, so that a spec that gives the fines the ballast's
// material is the run it was before these keys existed (and takes the single-material path).
void check_fines_material(const TriaxialSpec& s, const std::string& source, const std::set<std::string>& given,
                          toml::table& root) {
  toml::table& fouling = *root["fouling"].as_table();
  const ContactLawInfo& law = contact_law_info(s.contact_law);
  const std::vector<std::string> reads = contact_law_keys(law);
  for (const SharedLawParameter& p : shared_law_parameters()) {
    if (std::find(reads.begin(), reads.end(), p.row.key) != reads.end()) continue;
    if (given.count(p.row.key))
      throw SpecError(source + ": key 'fouling." + p.row.key + "': set, but material.law = \"" + s.law + "\" does not read it (it reads " +
                      contact_law_keys_text(law) + ")");
    fouling.erase(p.row.key);
  }
  const FoulingSpec& f = s.fouling;
  for (const ContactLawParameter& p : law.parameters)
    if (f.material.*p.member == s.material.*p.member) fouling.erase(p.key);
  if (f.friction_deg == s.friction_deg) fouling.erase("friction_deg");
  if (f.density_kg_m3 == s.density_kg_m3) fouling.erase("density_kg_m3");
  if (fines_have_own_contact_material(s) && rolling_requested(s))
    throw SpecError(source + ": keys 'fouling.young_pa', 'fouling.friction_deg' (the fines' own material) with rolling resistance "
                    "(material.rolling_*): rolling between two materials is not mixed; give the fines the ballast's material or "
                    "set rolling_stiffness and rolling_friction to 0");
}

bool fines_have_own_contact_material(const TriaxialSpec& s) {
  const FoulingSpec& f = s.fouling;
  if (!f.enabled()) return false;
  if (f.friction_deg != s.friction_deg) return true;
  for (const ContactLawParameter& p : contact_law_info(s.contact_law).parameters)
    if (f.material.*p.member != s.material.*p.member) return true;
  return false;
}

}  // namespace demcal
