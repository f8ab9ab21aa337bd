#pragma once
// The contact-law registry (LAMMPS GRANULAR's gran_sub_mod_register.cpp is the model): a law is one
// header with its pair and wall functions (contact_<name>.hpp) plus one row of kContactLaws
// (contact_laws.cpp) naming it, saying what it supports and how it estimates the critical time step.
// The force stage (forces.cpp) runs one instantiation of its loop per law; walls are partners of
// the same law (a virtual sphere of the particle's radius and material, as YADE's Ig2_Box_Sphere).
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace demcal {

enum class ContactLawKind { linear, hertz_mindlin };

// The parameters every law reads from; each law uses its own subset (ContactLawInfo::keys).
struct ContactLaw {
  ContactLawKind kind = ContactLawKind::linear;
  double young_pa = 15e6;
  double stiffness_ratio = 0.25;  // linear: ks/kn, YADE's FrictMat "poisson"
  double poisson_ratio = 0.25;    // hertz_mindlin: Poisson's ratio nu of the grains (and walls)
  // Rolling resistance between particles (contact_rolling.hpp): kr = rolling_stiffness * ks * R1 R2,
  // on when > 0. Its plastic limit (rolling_friction) lives in State, since the protocol switches it.
  double rolling_stiffness = 0;
  bool rolling() const { return rolling_stiffness > 0; }
};

struct ContactLawInfo {
  ContactLawKind kind;
  const char* name;              // material.law in a spec
  const char* keys;              // the [material] keys it reads besides friction and damping, ", "-separated
  const char* summary;           // one line for `demcal keys` and messages
  bool rolling_resistance;       // may be combined with material.rolling_*
  bool asperity_bonds;           // may carry parallel bonds (their time step assumes this law)
  const char* time_step_name;    // what numerics.timestep_factor multiplies
  // The law's critical time-step estimate for the smallest sphere, before timestep_factor.
  double (*critical_time_step_s)(const ContactLaw& law, double min_radius_m, double density_kg_m3);
};

std::span<const ContactLawInfo> contact_laws();
const ContactLawInfo& contact_law_info(ContactLawKind kind);
// Null when no law has that name.
const ContactLawInfo* find_contact_law(std::string_view name);
// The [material] keys a law reads (its keys, split).
std::vector<std::string> contact_law_keys(const ContactLawInfo& law);
// "\"linear\", \"hertz_mindlin\"": for messages.
std::string contact_law_names();

// YADE's PWaveTimeStep: R sqrt(rho / E).
double pwave_time_step_s(double radius_m, double density_kg_m3, double young_pa);
// The Rayleigh-wave time step of Hertz-Mindlin codes (EDEM, LIGGGHTS, Thornton):
// pi R sqrt(rho / G) / (0.1631 nu + 0.8766), G = E / (2 (1 + nu)).
double rayleigh_time_step_s(double radius_m, double density_kg_m3, double young_pa, double poisson_ratio);

}  // namespace demcal
