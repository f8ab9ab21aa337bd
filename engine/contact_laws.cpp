// The table of contact laws: adding a law is its header and one row here (contact_law.hpp).
#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>

#include "contact_law.hpp"

namespace demcal {

double pwave_time_step_s(double radius_m, double density_kg_m3, double young_pa) {
  return radius_m * std::sqrt(density_kg_m3 / young_pa);
}

double rayleigh_time_step_s(double radius_m, double density_kg_m3, double young_pa, double poisson_ratio) {
  const double shear_modulus_pa = young_pa / (2.0 * (1.0 + poisson_ratio));
  return std::numbers::pi * radius_m * std::sqrt(density_kg_m3 / shear_modulus_pa) / (0.1631 * poisson_ratio + 0.8766);
}

namespace {
double linear_time_step(const ContactLaw& law, double r, double rho) { return pwave_time_step_s(r, rho, law.young_pa); }
double hertz_mindlin_time_step(const ContactLaw& law, double r, double rho) {
  return rayleigh_time_step_s(r, rho, law.young_pa, law.poisson_ratio);
}

constexpr double kInf = INFINITY;
const ContactLawParameter kLinearParameters[] = {
    {"young_pa", &ContactLaw::young_pa, nullptr, 0, kInf, true, false, "Young's modulus E, Pa: kn = 2 E R1 R2/(R1+R2)"},
    {"stiffness_ratio", &ContactLaw::stiffness_ratio, "0.25", 0, kInf, true, false, "ks/kn (YADE's FrictMat \"poisson\")"},
};
const ContactLawParameter kHertzMindlinParameters[] = {
    {"young_pa", &ContactLaw::young_pa, nullptr, 0, kInf, true, false, "Young's modulus E, Pa: E* = E/(2(1-nu^2))"},
    {"poisson_ratio", &ContactLaw::poisson_ratio, "0.25", 0, 0.5, false, true, "Poisson's ratio nu of grains and walls"},
};

const ContactLawInfo kContactLaws[] = {
    {ContactLawKind::linear, "linear", kLinearParameters,
     "linear spring, Coulomb friction: kn = 2 E R1 R2/(R1+R2), ks = stiffness_ratio kn (YADE FrictPhys + CundallStrack)",
     true, true, "PWaveTimeStep R sqrt(rho/E)", linear_time_step},
    {ContactLawKind::hertz_mindlin, "hertz_mindlin", kHertzMindlinParameters,
     "Hertz normal force (4/3) E* sqrt(R*) d^1.5, no-slip Mindlin ks = 8 G* sqrt(R* d), Coulomb cap (YADE MindlinPhys + Mindlin)",
     true, false, "Rayleigh time step pi R sqrt(rho/G)/(0.1631 nu + 0.8766)", hertz_mindlin_time_step},
};
}  // namespace

std::span<const ContactLawInfo> contact_laws() { return kContactLaws; }

const ContactLawInfo& contact_law_info(ContactLawKind kind) {
  for (const ContactLawInfo& l : kContactLaws)
    if (l.kind == kind) return l;
  throw std::logic_error("contact law missing from kContactLaws");
}

const ContactLawInfo* find_contact_law(std::string_view name) {
  for (const ContactLawInfo& l : kContactLaws)
    if (name == l.name) return &l;
  return nullptr;
}

std::vector<std::string> contact_law_keys(const ContactLawInfo& law) {
  std::vector<std::string> out;
  for (const ContactLawParameter& p : law.parameters) out.emplace_back(p.key);
  return out;
}

std::string contact_law_keys_text(const ContactLawInfo& law) {
  std::string out;
  for (const ContactLawParameter& p : law.parameters) out += (out.empty() ? "" : ", ") + std::string(p.key);
  return out;
}

std::vector<SharedLawParameter> shared_law_parameters() {
  std::vector<SharedLawParameter> out;
  for (const ContactLawInfo& l : kContactLaws)
    for (const ContactLawParameter& p : l.parameters) {
      auto same = std::find_if(out.begin(), out.end(), [&](const SharedLawParameter& s) { return std::string_view(s.row.key) == p.key; });
      const std::string meaning = std::string(l.name) + ": " + p.meaning;
      if (same == out.end()) {
        out.push_back({p, meaning});
        continue;
      }
      // One spec key fills one member with one range and default, whichever law reads it.
      const ContactLawParameter& q = same->row;
      if (q.member != p.member || q.lo != p.lo || q.hi != p.hi || q.lo_open != p.lo_open || q.hi_open != p.hi_open ||
          (q.fallback == nullptr) != (p.fallback == nullptr) || (q.fallback && std::string_view(q.fallback) != p.fallback))
        throw std::logic_error(std::string("contact law parameter ") + p.key + ": the laws' rows disagree");
      same->meaning += "; " + meaning;
    }
  return out;
}

}  // namespace demcal
