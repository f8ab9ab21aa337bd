#pragma once
// The contact-law registry (LAMMPS GRANULAR's gran_sub_mod_register.cpp is the model). A law is:
// 1. one header, contact_<name>.hpp, with its pair and wall functions and a struct the force stage
//    instantiates its loops with (LinearContact, HertzMindlinContact are the examples), built from
//    the Model and providing
//      PairResult pair(tan_phi, dt, ri, rj, d, dist, vi, vj, wi, wj, shear&)   two class-0 spheres
//      PairResult pair_between(ci, cj, ...)                                    spheres of classes ci, cj
//      WallContact wall(r, overlap), wall_of(c, r, overlap)                    a sphere against a wall
//      double relative_rolling_stiffness(ri, rj, dist)                        kr = alpha ks R1 R2
//    where the PairResult carries the pair's forces and torques, and ks is the law's at distance dist;
// 2. one row of kContactLaws (contact_laws.cpp): its name in a spec, its parameters (each declared
//    once: the [material] key, the ContactLaw member it fills, range, default and meaning, from
//    which the spec's rules, `demcal keys`, the model and the fines' own material are made), what
//    it supports and how it estimates the critical time step;
// 3. one case in with_contact_law (forces.cpp), the only place the force stage names the laws.
// Walls are partners of the same law (a virtual sphere of the particle's radius and material, as
// YADE's Ig2_Box_Sphere). Rolling resistance is a sub-model every law carries (contact_rolling.hpp):
// the force stage updates it after the law's pair force, from the law's ks.
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace demcal {

enum class ContactLawKind { linear, hertz_mindlin };

// How the rolling spring and its limit are set (contact_rolling.hpp). Either goes with either law.
//   relative: kr = rolling_stiffness * ks * R1 R2, ks the law's tangential stiffness at the contact
//     (linear: ratio kn; hertz_mindlin: 8 G* a, so kr grows with the overlap), limit eta Fn min(R1, R2);
//     particle pairs only (YADE's CohFrictMat alphaKr / etaRoll).
//   yade_mindlin: kr = rolling_stiffness_nm_per_rad, a constant, limit eta |Fn| (R1 + R2)/2, and the
//     walls' contacts turn it too with R the sphere's (YADE's Ip2_FrictMat_FrictMat_MindlinPhys krot,
//     eta, with Law2_ScGeom_MindlinPhys_Mindlin includeMoment and ktwist 0).
enum class RollingConvention { relative, yade_mindlin };

// The parameters every law reads from; each law uses its own subset (ContactLawInfo::keys).
struct ContactLaw {
  ContactLawKind kind = ContactLawKind::linear;
  double young_pa = 15e6;
  double stiffness_ratio = 0.25;  // linear: ks/kn, YADE's FrictMat "poisson"
  double poisson_ratio = 0.25;    // hertz_mindlin: Poisson's ratio nu of the grains (and walls)
  // Rolling resistance (contact_rolling.hpp), on when the convention's stiffness is > 0. Its plastic
  // limit eta (rolling_friction) lives in State, since the protocol switches it like friction.
  RollingConvention rolling_convention = RollingConvention::relative;
  double rolling_stiffness = 0;             // relative: alpha, kr = alpha ks R1 R2
  double rolling_stiffness_nm_per_rad = 0;  // yade_mindlin: kr itself
  bool rolling() const {
    return rolling_convention == RollingConvention::relative ? rolling_stiffness > 0 : rolling_stiffness_nm_per_rad > 0;
  }
  // Whether the six walls' contacts carry a rolling moment too (one per sphere and wall, in State).
  bool rolling_at_walls() const { return rolling() && rolling_convention == RollingConvention::yade_mindlin; }
};

// One parameter of a law: read from material.<key> (and, for the fines' own material, from
// fouling.<key>, defaulting to the ballast's) into member.
struct ContactLawParameter {
  const char* key;
  double ContactLaw::*member;
  const char* fallback;  // default as TOML text; nullptr: required
  double lo, hi;         // physical range
  bool lo_open, hi_open; // exclusive bounds
  const char* meaning;   // with units
};

struct ContactLawInfo {
  ContactLawKind kind;
  const char* name;              // material.law in a spec
  std::span<const ContactLawParameter> parameters;  // what it reads besides friction, damping and rolling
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
// The [material] keys a law reads, and the same as one ", "-separated text for messages.
std::vector<std::string> contact_law_keys(const ContactLawInfo& law);
std::string contact_law_keys_text(const ContactLawInfo& law);
// Every law parameter key once, in registry order, with the meaning of each law that reads it
// ("linear: ...; hertz_mindlin: ..."): what the spec's [material] and [fouling] rules are made of.
struct SharedLawParameter {
  ContactLawParameter row;  // the first law's row (range, default and member agree across laws)
  std::string meaning;
};
std::vector<SharedLawParameter> shared_law_parameters();

// YADE's PWaveTimeStep: R sqrt(rho / E).
double pwave_time_step_s(double radius_m, double density_kg_m3, double young_pa);
// The Rayleigh-wave time step of Hertz-Mindlin codes (EDEM, LIGGGHTS, Thornton):
// pi R sqrt(rho / G) / (0.1631 nu + 0.8766), G = E / (2 (1 + nu)).
double rayleigh_time_step_s(double radius_m, double density_kg_m3, double young_pa, double poisson_ratio);

}  // namespace demcal
