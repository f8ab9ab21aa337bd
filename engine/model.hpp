#pragma once
// The immutable Model: what every replica of an experiment shares (material, contact law,
// controller gains, numerical settings). Built once, never changed during a run; per-run data
// (particles, walls, contacts) lives in State.
#include <string>
#include <vector>

#include "contact_law.hpp"
#include "vec3.hpp"

namespace demcal {

// Defaults are those of YADE's TriaxialStressController, so the same spec gives YADE's sample.
struct ServoOptions {
  double max_wall_speed_m_s = 1.0;    // split per axis by box dimensions: 3 L_axis / (Lx+Ly+Lz) * max
  double stress_damping = 0.25;       // share of the new correction dropped each step
  double strain_damping = 0.99;       // smoothing of strain-controlled walls towards their speed
  int stiffness_update_interval = 10; // steps between updates of the wall stiffness (always in the first 100)
};

// Parallel bonds of breakable asperities (contact_bond.hpp), Potyondy & Cundall (2004).
struct BondLaw {
  double normal_stiffness_pa_m = 0;  // kn per unit area, Pa/m
  double shear_stiffness_pa_m = 0;   // ks per unit area, Pa/m
  double normal_strength_pa = 0;     // tensile strength
  double shear_strength_pa = 0;
  double radius_factor = 1.0;        // Rb = factor * min(R1, R2)
};

// A material of its own for some spheres (the fines of a fouled sample): a sphere of class c >= 1
// (State::material_class) is made of extra_materials[c - 1]; class 0 is the Model's law with the
// State's friction. Two materials meet as YADE's Ip2 functors mix them (contact_linear.hpp,
// contact_hertz_mindlin.hpp), with the smaller friction angle.
struct ExtraMaterial {
  ContactLaw law;             // of the Model's kind; rolling resistance is not mixed (refused by the spec)
  double friction_tan = 0;    // fixed: the protocol's friction switch acts on class 0
};

// Classes in one run (class 0 and at most three extra materials).
constexpr int kMaxMaterials = 4;

struct Model {
  ContactLaw law;               // which law and its parameters (contact_law.hpp)
  std::vector<ExtraMaterial> extra_materials;  // empty: one material, the single-material code path
  BondLaw bond;                  // used only by a State that has bonds
  double density_kg_m3 = 2600;
  double damping = 0.2;          // Cundall non-viscous damping coefficient
  double dt_s = 0;               // time step: timestep_factor * the law's critical estimate
  double skin_m = 0;             // Verlet skin; list rebuilt when a particle moved more than skin/2
  Vec3 gravity_m_s2;             // zero for the triaxial test; for settling and heaps
  ServoOptions servo;
  // Execution, not physics: OpenMP threads for this run's stages. Every count gives the same bits
  // (forces.cpp), so it is in no run key.
  int threads = 1;
};

}  // namespace demcal
