// Random sequential addition of spheres into the voids of a State (fines into a compressed
// skeleton): pure geometry, the State is only read.
#include <algorithm>
#include <cmath>

#include "engine.hpp"

namespace demcal {

namespace {
// A uniform grid of cells at least `min_cell` wide over the box [lo, hi], listing sphere indices.
struct BoxGrid {
  Vec3 lo;
  int dims[3] = {1, 1, 1};
  double cell[3] = {1, 1, 1};
  std::vector<std::vector<uint32_t>> cells;
  BoxGrid(Vec3 lo_m, Vec3 hi_m, double min_cell, size_t max_cells) : lo(lo_m) {
    double count = 1;
    for (int a = 0; a < 3; ++a) count *= std::max(1.0, (hi_m[a] - lo_m[a]) / min_cell);
    const double shrink = std::max(1.0, std::cbrt(count / static_cast<double>(max_cells)));
    for (int a = 0; a < 3; ++a) {
      dims[a] = std::max(1, static_cast<int>((hi_m[a] - lo_m[a]) / min_cell / shrink));
      cell[a] = (hi_m[a] - lo_m[a]) / dims[a];
    }
    cells.resize(static_cast<size_t>(dims[0]) * dims[1] * dims[2]);
  }
  int coord(Vec3 p, int a) const { return std::clamp(static_cast<int>((p[a] - lo[a]) / cell[a]), 0, dims[a] - 1); }
  size_t index(int x, int y, int z) const { return (static_cast<size_t>(z) * dims[1] + y) * dims[0] + x; }
  void add(Vec3 p, uint32_t i) { cells[index(coord(p, 0), coord(p, 1), coord(p, 2))].push_back(i); }
  // Whether a sphere (p, r) overlaps any listed sphere, within `reach` >= r + the largest listed radius.
  template <class RadiusOf, class CentreOf>
  bool overlaps(Vec3 p, double r, double reach, RadiusOf radius_of, CentreOf centre_of) const {
    int c0[3], c1[3];
    for (int a = 0; a < 3; ++a) {
      const int span = static_cast<int>(std::ceil(reach / cell[a]));
      const int ca = coord(p, a);
      c0[a] = std::max(0, ca - span), c1[a] = std::min(dims[a] - 1, ca + span);
    }
    for (int z = c0[2]; z <= c1[2]; ++z)
      for (int y = c0[1]; y <= c1[1]; ++y)
        for (int x = c0[0]; x <= c1[0]; ++x)
          for (uint32_t o : cells[index(x, y, z)]) {
            const double rr = r + radius_of(o);
            if (norm2(centre_of(o) - p) < rr * rr) return true;
          }
    return false;
  }
};
}  // namespace

std::vector<Vec3> place_in_voids(const State& s, const std::vector<double>& radii, Vec3 region_lo, Vec3 region_hi, Rng& rng,
                                 int max_tries) {
  std::vector<Vec3> placed;
  if (radii.empty()) return placed;
  double rmax_existing = 0, rmax_new = 0;
  for (double r : s.radius_m) rmax_existing = std::max(rmax_existing, r);
  for (double r : radii) rmax_new = std::max(rmax_new, r);
  Vec3 box_lo, box_hi;
  for (int a = 0; a < 3; ++a) box_lo[a] = s.walls.position_m[2 * a], box_hi[a] = s.walls.position_m[2 * a + 1];
  // Existing spheres in cells sized by their largest radius, new ones in cells sized by theirs.
  BoxGrid existing(box_lo, box_hi, 2.0 * std::max(rmax_existing, rmax_new), 4 * s.size() + 8);
  for (size_t i = 0; i < s.size(); ++i) existing.add(s.position_m[i], static_cast<uint32_t>(i));
  BoxGrid fresh(box_lo, box_hi, 2.0 * rmax_new, 4 * radii.size() + 8);
  std::vector<double> placed_radius;
  placed.reserve(radii.size());
  placed_radius.reserve(radii.size());
  auto existing_radius = [&](uint32_t o) { return s.radius_m[o]; };
  auto existing_centre = [&](uint32_t o) { return s.position_m[o]; };
  auto fresh_radius = [&](uint32_t o) { return placed_radius[o]; };
  auto fresh_centre = [&](uint32_t o) { return placed[o]; };
  for (double r : radii) {
    bool done = false;
    for (int attempt = 0; attempt < max_tries && !done; ++attempt) {
      Vec3 p;
      for (int a = 0; a < 3; ++a) {
        const double lo = std::max(region_lo[a], box_lo[a]) + r, hi = std::min(region_hi[a], box_hi[a]) - r;
        p[a] = rng.uniform(lo, std::max(lo, hi));
      }
      if (existing.overlaps(p, r, r + rmax_existing, existing_radius, existing_centre)) continue;
      if (fresh.overlaps(p, r, r + rmax_new, fresh_radius, fresh_centre)) continue;
      fresh.add(p, static_cast<uint32_t>(placed.size()));
      placed.push_back(p);
      placed_radius.push_back(r);
      done = true;
    }
    if (!done) break;  // jammed: the caller reports how far it got
  }
  return placed;
}

}  // namespace demcal
