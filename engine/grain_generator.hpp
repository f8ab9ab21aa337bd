#pragma once
// Angular multi-sphere grains (Ngo et al., seed 004, model ballast as clumps of 25 to 40 spheres):
// a convex polyhedron of ballast-like proportions, filled greedily with overlapping spheres.
//   The polyhedron: the planes tangent to the ellipsoid of semi-axes a = L/2, b = EI a, c = FI b
//   along `faces` random normals and the six axis directions, so that its long, intermediate and
//   short dimensions are exactly L, EI L and FI EI L (elongation EI = I/L, flatness FI = S/I).
//   The fill: sample points on a grid inside it; each candidate sphere is the largest one inscribed
//   at a sample point; the next sphere is the candidate that covers the most points not yet
//   covered (ties: the lower index), until `spheres` are placed. Every sphere lies inside the
//   polyhedron, so the clump never reaches beyond its outline.
#include <cstdint>
#include <vector>

#include "clump_shape.hpp"

namespace demcal {

// { x : normal_k . x <= offset_k for every k }, normals of unit length.
struct ConvexPolyhedron {
  std::vector<Vec3> normal;
  std::vector<double> offset;
  // Distance from x to the nearest face (negative outside): the radius of the largest sphere at x.
  double inscribed_radius_m(Vec3 x) const;
  Vec3 half_extent_m;  // the axis-aligned half box that holds it
};

// Throws std::invalid_argument unless length > 0, 0 < flatness, elongation <= 1 and faces >= 0.
ConvexPolyhedron ballast_polyhedron(double length_m, double elongation, double flatness, int faces, uint64_t seed);

// Long, intermediate and short dimensions (L >= I >= S).
struct GrainDimensions {
  double long_m = 0, intermediate_m = 0, short_m = 0;
  double elongation() const { return intermediate_m / long_m; }
  double flatness() const { return short_m / intermediate_m; }
};

// The extents of a clump's union along its principal axes of inertia.
GrainDimensions clump_dimensions(const ClumpTemplate& t, const ClumpMassProperties& properties);

struct FilledGrain {
  ClumpTemplate grain;
  double polyhedron_volume_m3 = 0;   // from the sample points
  double covered_fraction = 0;       // of the polyhedron's sample points inside the union
  long sample_points = 0;
};

// spheres >= 1; candidates smaller than min_radius_fraction x the largest inscribed sphere are not
// used (they would shorten the time step for little volume); samples_per_length points along L.
FilledGrain fill_polyhedron(const ConvexPolyhedron& p, int spheres, double min_radius_fraction = 0.25, int samples_per_length = 48);

}  // namespace demcal
