#pragma once
// Fouling (Jimenez et al., seed 002): after isotropic compression and before shearing, fine spheres
// are inserted into the voids of the compressed skeleton so that
//   VCI = V_fines,total / V_voids,   V_fines,total = V_solid,fines / (1 - n_f),
// the corrected Eq. 1 of 002 (seeds/TARGETS.md b.3), with V_voids measured on the skeleton. The
// fines go in by random sequential addition (no overlap with the skeleton or each other; the
// skeleton does not move), optionally at a fraction of their radius and then grown, and the sample
// relaxes to sigma3 with the walls servoing at the shearing friction before the deviator is applied.
#include <cstdint>
#include <string>
#include <vector>

#include "engine.hpp"
#include "spec.hpp"
#include "triaxial.hpp"

namespace demcal {

// N_f = VCI V_void (1 - n_f) / E[v_f], with E[v_f] = pi/6 D_f^3 (1 + s^2) for D uniform in D_f (1 +- s).
double fines_for_vci(double vci, double void_volume_m3, double porosity, double fine_diameter_m, double spread);
// The inverse: the VCI that fines of this solid volume make in these voids.
double vci_of_fines(double fines_solid_volume_m3, double void_volume_m3, double porosity);
// The corrected Eq. 1 of 002 from masses: VCI = ((1 + e_f)/e_b) (G_b/G_f) (M_f/M_b).
double vci_from_masses(double e_fines, double e_ballast, double gravity_ballast, double gravity_fines, double mass_fines,
                       double mass_ballast);

struct FoulingResult {
  size_t fines = 0;
  double vci = 0;                  // achieved, from the fines' volume at full size
  double void_volume_m3 = 0;       // of the skeleton when the fines went in
  double fine_mean_diameter_m = 0;
  size_t first_fine = 0;                // State index of the first fine
  std::vector<double> full_radius_m;    // of each fine, in State order
  // The fouled sample's Model, for every step after the fines go in: the skeleton's, with the
  // fines' material (a second class when theirs differs), the shorter of the skeleton's and the
  // fines' own time step (with their density scale) and the skin of all spheres. The skeleton's
  // Model is not changed; each phase runs on one Model that stays fixed.
  Model model;
};

// Inserts the fines of spec.fouling into a compressed State, which was made with `skeleton`, and
// returns the Model of the fouled sample beside them. Fines are appended after the skeleton's
// spheres in Morton order, at rest, at insertion_radius_factor of their radius (State radii; masses
// are those at full size). Their time step needs the smallest fine drawn, and their count the
// skeleton's voids after compression, so the fouled Model cannot be made before the first step.
// Throws SampleError naming the keys when they do not fit (jammed): what VCI was reached and what
// to change.
FoulingResult insert_fines(const TriaxialSpec& spec, uint64_t seed, const Model& skeleton, State& state);

// Grows the fines to full size over fouling.growth_steps (when inserted small), then holds the walls
// at sigma3 at the shearing friction until the stability criterion holds. "" or why it failed.
std::string relax_fouled_sample(const TriaxialSpec& spec, const Model& model, State& state, const FoulingResult& fines,
                                const ProgressFn& progress = {});

}  // namespace demcal
