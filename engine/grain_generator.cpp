#include "grain_generator.hpp"

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <stdexcept>

#include "rng.hpp"
#include "vec3.hpp"

namespace demcal {

double ConvexPolyhedron::inscribed_radius_m(Vec3 x) const {
  double r = INFINITY;
  for (size_t k = 0; k < normal.size(); ++k) r = std::min(r, offset[k] - dot(normal[k], x));
  return r;
}

ConvexPolyhedron ballast_polyhedron(double length_m, double elongation, double flatness, int faces, uint64_t seed) {
  if (!(length_m > 0) || !(elongation > 0 && elongation <= 1) || !(flatness > 0 && flatness <= 1) || faces < 0)
    throw std::invalid_argument("ballast_polyhedron: expected length > 0, elongation and flatness in (0, 1], faces >= 0");
  const double a = 0.5 * length_m, b = elongation * a, c = flatness * b;
  ConvexPolyhedron p;
  p.half_extent_m = {a, b, c};
  // Support function of the ellipsoid: h(n) = sqrt(a^2 nx^2 + b^2 ny^2 + c^2 nz^2).
  auto add = [&](Vec3 n) {
    p.normal.push_back(n);
    p.offset.push_back(std::sqrt(a * a * n.x * n.x + b * b * n.y * n.y + c * c * n.z * n.z));
  };
  for (int axis = 0; axis < 3; ++axis)
    for (double sign : {1.0, -1.0}) {
      Vec3 n{};
      n[axis] = sign;
      add(n);
    }
  Rng rng(seed, RngStream::shuffle);
  for (int k = 0; k < faces; ++k) {
    const double z = 2.0 * rng.uniform() - 1.0, phi = 2.0 * kPi * rng.uniform(), s = std::sqrt(1.0 - z * z);
    add({s * std::cos(phi), s * std::sin(phi), z});
  }
  return p;
}

GrainDimensions clump_dimensions(const ClumpTemplate& t, const ClumpMassProperties& m) {
  double extent[3];
  for (int a = 0; a < 3; ++a) {
    double lo = INFINITY, hi = -INFINITY;
    for (size_t k = 0; k < t.radius_m.size(); ++k) {
      if (is_asperity(t, k)) continue;
      const double x = dot(t.centre_m[k] - m.centroid_m, m.principal_axes[a]);
      lo = std::min(lo, x - t.radius_m[k]), hi = std::max(hi, x + t.radius_m[k]);
    }
    extent[a] = hi - lo;
  }
  std::sort(extent, extent + 3);
  return {extent[2], extent[1], extent[0]};
}

FilledGrain fill_polyhedron(const ConvexPolyhedron& p, int spheres, double min_radius_fraction, int samples_per_length) {
  if (spheres < 1 || samples_per_length < 4 || !(min_radius_fraction >= 0 && min_radius_fraction < 1))
    throw std::invalid_argument("fill_polyhedron: expected spheres >= 1, samples_per_length >= 4, min_radius_fraction in [0, 1)");
  const Vec3 half = p.half_extent_m;
  const double h = 2.0 * std::max({half.x, half.y, half.z}) / samples_per_length;
  int n[3];
  for (int a = 0; a < 3; ++a) n[a] = std::max(1, static_cast<int>(std::ceil(2.0 * half[a] / h)));
  const double step[3] = {2.0 * half.x / n[0], 2.0 * half.y / n[1], 2.0 * half.z / n[2]};
  std::vector<Vec3> point;
  std::vector<double> room;  // inscribed radius at each point
  std::vector<long> index_of(static_cast<size_t>(n[0]) * n[1] * n[2], -1);  // grid cell -> sample point
  std::vector<std::array<int, 3>> cell_of;
  for (int i = 0; i < n[0]; ++i)
    for (int j = 0; j < n[1]; ++j)
      for (int k = 0; k < n[2]; ++k) {
        const Vec3 x{-half.x + (i + 0.5) * step[0], -half.y + (j + 0.5) * step[1], -half.z + (k + 0.5) * step[2]};
        const double r = p.inscribed_radius_m(x);
        if (r <= 0) continue;
        index_of[(static_cast<size_t>(i) * n[1] + j) * n[2] + k] = static_cast<long>(point.size());
        point.push_back(x), room.push_back(r), cell_of.push_back({i, j, k});
      }
  FilledGrain out;
  out.sample_points = static_cast<long>(point.size());
  const double cell = (2.0 * half.x / n[0]) * (2.0 * half.y / n[1]) * (2.0 * half.z / n[2]);
  out.polyhedron_volume_m3 = cell * static_cast<double>(point.size());
  if (point.empty()) throw std::invalid_argument("fill_polyhedron: the polyhedron holds no sample point");

  // Candidates: every sample point with room for a sphere of at least the minimum radius; each
  // with the set of sample points its sphere covers, as a bitset.
  const double r_max = *std::max_element(room.begin(), room.end());
  const size_t words = (point.size() + 63) / 64;
  std::vector<size_t> candidate;
  for (size_t q = 0; q < point.size(); ++q)
    if (room[q] >= min_radius_fraction * r_max) candidate.push_back(q);
  std::vector<uint64_t> covers(candidate.size() * words, 0);
  for (size_t c = 0; c < candidate.size(); ++c) {
    const Vec3 centre = point[candidate[c]];
    const double r = room[candidate[c]], r2 = r * r;
    // Only the grid cells within r of the centre.
    int lo[3], hi[3];
    for (int a = 0; a < 3; ++a) {
      const int reach = static_cast<int>(std::ceil(r / step[a]));
      lo[a] = std::max(0, cell_of[candidate[c]][a] - reach), hi[a] = std::min(n[a] - 1, cell_of[candidate[c]][a] + reach);
    }
    for (int i = lo[0]; i <= hi[0]; ++i)
      for (int j = lo[1]; j <= hi[1]; ++j)
        for (int k = lo[2]; k <= hi[2]; ++k) {
          const long q = index_of[(static_cast<size_t>(i) * n[1] + j) * n[2] + k];
          if (q >= 0 && norm2(point[q] - centre) <= r2) covers[c * words + q / 64] |= uint64_t{1} << (q % 64);
        }
  }
  std::vector<uint64_t> covered(words, 0);
  out.grain.name = "polyhedron fill";
  for (int s = 0; s < spheres; ++s) {
    long best_gain = -1;
    size_t best = 0;
    for (size_t c = 0; c < candidate.size(); ++c) {
      long gain = 0;
      for (size_t w = 0; w < words; ++w) gain += std::popcount(covers[c * words + w] & ~covered[w]);
      if (gain > best_gain) best_gain = gain, best = c;
    }
    if (best_gain <= 0) break;  // every sample point is covered: more spheres add nothing
    for (size_t w = 0; w < words; ++w) covered[w] |= covers[best * words + w];
    out.grain.centre_m.push_back(point[candidate[best]]);
    out.grain.radius_m.push_back(room[candidate[best]]);
  }
  long count = 0;
  for (uint64_t w : covered) count += std::popcount(w);
  out.covered_fraction = static_cast<double>(count) / static_cast<double>(point.size());
  return out;
}

}  // namespace demcal
