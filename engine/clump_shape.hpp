#pragma once
// Rigid clump templates: a clump is a union of spheres in its own frame. Its mass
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
  // Breakable asperities: per sphere, the index of the core sphere it is bonded to, or -1 for a
  // core sphere. Empty when the template has none. Asperities are separate bodies, not part of
  // the rigid clump (McDowell & Li).
  std::vector<int> asperity_host = {};
};

inline bool is_asperity(const ClumpTemplate& t, size_t k) { return !t.asperity_host.empty() && t.asperity_host[k] >= 0; }
// The rigid body alone: the template without its asperities.
ClumpTemplate core_spheres(const ClumpTemplate& t);
double asperity_volume_m3(const ClumpTemplate& t);  // sum of the asperity spheres' volumes
size_t asperity_count(const ClumpTemplate& t);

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

// Several templates in one sample (a library of grain shapes: Ngo et al.'s six ballast grains):
// each grain takes one, by index. A single template is a library of one.
struct ClumpLibrary {
  std::vector<ClumpTemplate> shapes;
  std::vector<ClumpMassProperties> properties;  // of each shape's core, as union_mass_properties gives them
  size_t size() const { return shapes.size(); }
};

// cells_per_diameter voxels across the smallest sphere's diameter, averaged over `shifts` grids
// offset by a fixed pseudo-random sequence (so the result is deterministic). Throws
// std::invalid_argument on an empty template or a radius <= 0. Asperities are left out: these are
// the rigid body's properties.
ClumpMassProperties union_mass_properties(const ClumpTemplate& t, int cells_per_diameter = 60, int shifts = 8);

// 2-D shape indices of the clump's silhouette, as an image analysis of grains lying on a sheet
// gives them (Kumara & Hayano, ImageJ): circularity C = 4 pi A / P^2 and axis ratio b/a of the
// ellipse with the silhouette's second moments of area, averaged over random orientations. The
// silhouette is the union of the projected discs: P is exact (the arcs of each circle not covered
// by another), A and the second moments come from a raster of `raster` pixels across it.
struct ProjectionIndices {
  double circularity_mean = 0, circularity_sd = 0;
  double axis_ratio_mean = 0, axis_ratio_sd = 0;
  int orientations = 0;
};
ProjectionIndices projection_indices(const ClumpTemplate& t, int orientations = 200, int raster = 256);

}  // namespace demcal
