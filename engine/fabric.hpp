#pragma once
// Micromechanics of the contact network (Ngo et al., seed 004): the fabric tensor of contact
// normals, the normal- and tangential-force anisotropies, the Love-Weber average stress, contact
// counts by kind, coordination with and without rattlers, the distribution of normal forces and
// an equal-solid-angle histogram of the normals. The seed prints no formulas; these are the
// second-order 3D forms of Ouadfel & Rothenburg (2001) as seeds/TARGETS.md c.6 states them:
//   phi_ij = <n_i n_j>,  a_ij = (15/2)(phi_ij - delta_ij/3),
//   F^n_ij = <f_n n_i n_j / (1 + a_kl n_k n_l)>,  f_0 = F^n_kk,  a^n_ij = (15/2)(F^n_ij - f_0 delta_ij/3)/f_0,
//   F^t_ij = <f_t,i n_j / (1 + a_kl n_k n_l)>,  a^t_ij = 5 sym(F^t)_ij / f_0,
//   scalar x = sign sqrt((3/2) x_ij x_ij), + when the major principal direction is the loading axis,
//   and the stress-force-fabric relation q/p ~ (2/5)(a + a_n + (3/2) a_t).
// Contacts are between bodies (a clump is one body: its branch vectors join centroids), walls
// excluded; bond forces (asperities) are not contact forces and are left out.
#include <array>
#include <cstdint>
#include <vector>

#include "engine.hpp"

namespace demcal {

using Tensor3 = std::array<std::array<double, 3>, 3>;

// One contact between two bodies i and j.
struct FabricContact {
  Vec3 normal;               // unit, from i to j
  double normal_force_n;     // f_n >= 0
  Vec3 tangential_force_n;   // f_t on j, perpendicular to the normal
  Vec3 branch_m;             // centre of j minus centre of i (clumps: centroids)
};

struct Anisotropy {
  long contacts = 0;
  Tensor3 fabric{};                // phi_ij, trace 1
  Tensor3 a{}, a_n{}, a_t{};       // the second-order coefficients (deviatoric)
  double f0_n = 0;                 // mean normal force of the fit, F^n_kk
  double a_scalar = 0, an_scalar = 0, at_scalar = 0;
  double fabric_spread = 0;        // phi_1 - phi_3, the raw deviatoric fabric
  double major_tilt_deg = 0;       // a_ij's major principal direction from the loading axis
  double rb_q_over_p = 0;          // (2/5)(a + a_n + (3/2) a_t)
  double ft_over_fn = 0;           // sum |f_t| / sum f_n: how much friction the network carries
};
// loading_axis: 0 x, 1 y, 2 z (the triaxial test's axial direction is z).
Anisotropy second_order_anisotropy(const std::vector<FabricContact>& contacts, int loading_axis = 2);

// What a snapshot of a State measures. fine_radius_below_m > 0 classifies spheres of smaller
// radius as fines (fouling, binary mixtures): contacts are coarse-coarse, coarse-fine or fine-fine.
struct FabricOptions {
  double fine_radius_below_m = 0;
  int rose_polar_bins = 9;        // equal solid angle: uniform in cos(theta) over the upper hemisphere
  int rose_azimuth_bins = 12;
  double force_bin_width = 0.1;   // of f_n / <f_n>
  int loading_axis = 2;
};

enum ContactKind { coarse_coarse = 0, coarse_fine = 1, fine_fine = 2 };

struct FabricSnapshot {
  size_t bodies = 0, rattlers = 0;     // rattlers: bodies with no or one body contact (Thornton 2000)
  double coordination = 0;             // 2 N_c / bodies (body-body contacts; walls not counted)
  double coordination_no_rattlers = 0; // Thornton's mechanical coordination (2 N_c - N_1) / (N - N_0 - N_1)
  std::array<long, 3> contacts_by_kind{};
  std::array<double, 3> mean_normal_force_by_kind{};
  double mean_normal_force_n = 0, max_normal_force_n = 0;
  Anisotropy all;                      // every body-body contact
  Anisotropy coarse;                   // coarse-coarse only (equal to all without fines)
  Tensor3 love_weber_pa{};             // (1/V)(sum_c f_i l_j + sum_walls f_i (x_c - x_body)_j), compression positive
  std::array<double, 3> wall_stress_pa{};  // mean of the two walls of each axis
  // Histogram of the normals folded into the upper hemisphere (n -> -n): per bin (polar-major,
  // cos(theta) from 1 down to 0) the count and the mean normal force (0 when empty).
  std::vector<long> rose_count;
  std::vector<double> rose_mean_force_n;
  // f_n / <f_n> in bins of force_bin_width from 0: counts (the last bin ends at the maximum).
  std::vector<long> force_histogram;
};

FabricSnapshot measure_fabric(const Model& model, const State& state, const FabricOptions& options = {});

}  // namespace demcal
