#pragma once
// The triaxial spec: TOML file -> validated, typed options. Every key is declared once in a schema
// (spec.cpp) with its type, default or requiredness, physical range and meaning; unknown keys,
// missing keys, wrong types and out-of-range values raise SpecError naming the file, the key and
// what was expected, before anything runs.
#include <cstdint>
#include <stdexcept>
#include <string>

#include "clump_shape.hpp"
#include <vector>

#include "engine.hpp"

namespace demcal {

struct SpecError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// [fouling]: fines inserted into the voids of the compressed skeleton before shearing (Jimenez et
// al., seed 002), at a void contaminant index VCI = V_fines,total / V_voids (experiments/fouling.hpp).
struct FoulingSpec {
  double vci = 0;                      // 0: clean (no [fouling] in the canonical text)
  double size_ratio = 10;              // D_b / D_f, D_b = sample.diameter_m
  double diameter_spread = 0;          // fines' diameters uniform in D_f (1 +- spread)
  double porosity = 0.36;              // n_f: the fines' own porosity, V_fines,total = V_solid,f / (1 - n_f)
  std::string placement = "uniform";   // or "bottom": the voids filled from the bottom wall up to VCI x H
  double insertion_radius_factor = 1;  // inserted at this fraction of their radius, then grown (< 1 reaches high VCI)
  long growth_steps = 5000;            // steps over which inserted fines grow to full size
  double density_scale = 1;            // fines' density x this (opt-in mass scaling, see fouling.hpp)
  // The fines' own material; by default the ballast's (then kept out of the canonical text): the
  // contact law's parameters (ContactLawInfo::parameters fill them), friction and density.
  ContactLaw material;
  double friction_deg = 0;
  double density_kg_m3 = 0;            // before density_scale
  bool enabled() const { return vci > 0; }
  double fine_diameter_m(double coarse_diameter_m) const { return coarse_diameter_m / size_ratio; }
};

// [simulator]: an external engine runs the triaxial test instead of demcal's (experiments/simulator.hpp).
struct SimulatorSpec {
  std::string command;              // the template; empty: demcal's own engine
  double timeout_s = 3600;
  std::string version_command;      // empty: the command's first word with --version
  std::vector<std::string> files;   // more files whose content enters the run key
  std::string folder;               // the spec's folder: where the command runs and files are found
  bool enabled() const { return !command.empty(); }
};

struct TriaxialSpec {
  std::string source;          // file name (or "<text>") for messages
  std::string canonical_toml;  // the spec after overrides, with defaults filled in: hashed and stored

  // [sample]
  long particles = 0;
  std::string shape = "sphere";      // or "clump"
  // shape = "clump": the templates (one, or a library), read when the spec is loaded, with their
  // cores' mass properties computed once then; and how a grain picks its template from a library:
  // "random" (uniformly) or "nearest_size" (the template whose own equal-volume diameter is nearest
  // the grain's, on a log scale: a library made at sieve sizes).
  ClumpLibrary clumps;
  std::string clump_choice = "random";
  std::string clump_placement = "replace";  // or "insert" (see prepare_sample)
  SizeDistribution sizes;
  double density_kg_m3 = 0;
  double initial_solid_fraction = 0.3;
  double height_ratio = 1.0;  // the triaxial cell's height over its width as the cloud is made

  // [material]
  std::string law = "linear";        // a name of the contact-law registry (contact_law.hpp)
  ContactLawKind contact_law = ContactLawKind::linear;
  // The contact law's parameters as ContactLawInfo::parameters declare them (young_pa, and
  // stiffness_ratio or poisson_ratio); the law's kind and rolling resistance are the Model's.
  ContactLaw material;
  double friction_deg = 0;
  double damping = 0.2;
  std::string rolling_convention = "relative";  // "relative" or "yade_mindlin" (contact_law.hpp)
  RollingConvention rolling = RollingConvention::relative;  // the same, resolved
  double rolling_stiffness = 0;       // relative: kr = value * ks * R1 R2
  double rolling_stiffness_nm_per_rad = 0;  // yade_mindlin: kr
  double rolling_friction = 0;        // |M_roll| <= value * Fn * lever (min(R1, R2), or (R1 + R2)/2)

  // [triaxial]
  double confining_pa = 0;
  double compaction_friction_deg = 0;
  double relative_density = 0;      // 0: off; a target Dr that a study resolves into compaction_friction_deg
  double compaction_rolling_friction = 0;
  double strain_rate_per_s = 0;     // the rate this sample shears at (with triaxial.rate_reference_particles, scaled)
  double final_axial_strain = 0;
  double stability_criterion = 0.001;
  double stress_tolerance = 0.01;
  long check_interval_steps = 200;
  double curve_strain_step = 0.0025;
  long max_compression_steps = 0;  // 0: chosen from the sample (see triaxial.cpp)

  // [bonds] (only for clump templates with asperities)
  BondLaw bonds;

  // [fouling]
  FoulingSpec fouling;

  // [servo]
  ServoOptions servo;

  // [simulator]
  SimulatorSpec simulator;

  // [numerics]
  double timestep_factor = 0.5;
  double verlet_skin_factor = 0.1;  // skin = factor * mean diameter
};

// "section.key=value"; value is read as TOML (25, 1.5e7, true, "text"), bare words as strings.
struct Override {
  std::string key;
  std::string value;
};
Override parse_override(const std::string& text);  // throws SpecError on a missing '='

TriaxialSpec load_spec(const std::string& path, const std::vector<Override>& overrides = {});
// True when the fines of a fouled sample differ from the ballast in a contact parameter (E, the law's
// ratio, friction): then they are a material class of their own (engine/model.hpp ExtraMaterial).
bool fines_have_own_contact_material(const TriaxialSpec& spec);

TriaxialSpec parse_spec(const std::string& toml_text, const std::string& source,
                        const std::vector<Override>& overrides = {});

// The kind of a spec key: "number", "integer", "string", or "" when there is no such key.
std::string spec_key_kind(const std::string& dotted_key);

// One line per key: name, type, default or "required", range, meaning. For `demcal keys`.
std::string describe_spec_keys();
// One line per contact law of the registry (contact_law.hpp): what it reads, its time step.
std::string describe_contact_laws();

}  // namespace demcal
