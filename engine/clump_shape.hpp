#pragma once
// Rigid clump templates (issue 5): a clump is a union of spheres in its own frame. Its mass
// properties come from the union, overlaps counted once, never from the sum of the spheres: the
// indicator of the union is integrated by the midpoint rule on voxel grids shifted by random
// offsets (a randomised quadrature: each shift is unbiased), and the spread over the shifts gives
// the standard error of the mean that is reported.
#include <array>
#include <string>
#include <vector>

#include "vec3.hpp"

namespace demcal {

struct ClumpTemplate {
  std::string name;
  std::vector<Vec3> centre_m;    // sphere centres in the template frame
  std::vector<double> radius_m;
};

struct ClumpMassProperties {
  double volume_m3 = 0;
  Vec3 centroid_m;                                   // in the template frame
  std::array<double, 3> principal_inertia_m5{};      // per unit density, ascending (kg m2 per kg/m3)
  std::array<Vec3, 3> principal_axes;                // unit vectors in the template frame
  double sum_of_spheres_m3 = 0;                      // what a naive sum would give
  double volume_error_m3 = 0;                        // standard error of volume_m3 over the shifts
  std::array<double, 3> inertia_error_m5{};          // standard errors of the principal moments
  double cell_m = 0;                                 // voxel edge
  int shifts = 0;
};

// cells_per_diameter voxels across the smallest sphere's diameter, averaged over `shifts` grids
// offset by a fixed pseudo-random sequence (so the result is deterministic). Throws
// std::invalid_argument on an empty template or a radius <= 0.
ClumpMassProperties union_mass_properties(const ClumpTemplate& t, int cells_per_diameter = 60, int shifts = 8);

}  // namespace demcal
