// Neighbour search: a uniform cell grid (cell >= largest diameter + skin) builds a half Verlet
// list of pairs closer than r_i + r_j + skin. It is rebuilt only when some particle has moved
// more than skin/2 since the last build, so no contact can be missed in between. Work per build
// and per step is O(N).
#include <algorithm>
#include <cmath>

#include "engine.hpp"

namespace demcal {

void build_neighbors(const Model& model, State& s) {
  const size_t n = s.size();
  NeighborList& nl = s.neighbors;
  const double skin = model.skin_m;

  Vec3 lo = s.position_m[0], hi = s.position_m[0];
  double rmax = 0;
  for (size_t i = 0; i < n; ++i) {
    for (int a = 0; a < 3; ++a) {
      lo[a] = std::min(lo[a], s.position_m[i][a]);
      hi[a] = std::max(hi[a], s.position_m[i][a]);
    }
    rmax = std::max(rmax, s.radius_m[i]);
  }
  const double min_cell = 2.0 * rmax + skin;
  int dims[3];
  double inv_cell[3];
  double extent[3], cells_wanted = 1;
  for (int a = 0; a < 3; ++a) {
    extent[a] = std::max(hi[a] - lo[a], 1e-12);
    cells_wanted *= std::max(1.0, extent[a] / min_cell);
  }
  // No more than ~4 cells per particle: a sample that flew apart must not allocate a huge grid.
  const double shrink = std::max(1.0, std::cbrt(cells_wanted / (4.0 * static_cast<double>(n) + 8.0)));
  for (int a = 0; a < 3; ++a) {
    dims[a] = std::max(1, static_cast<int>(extent[a] / min_cell / shrink));
    inv_cell[a] = dims[a] / extent[a] * (1.0 - 1e-12);
  }
  const size_t ncells = static_cast<size_t>(dims[0]) * dims[1] * dims[2];

  // Counting sort of particles into cells.
  std::vector<uint32_t> cell_of(n), cell_start(ncells + 1, 0), in_cell(n);
  auto cell_coord = [&](size_t i, int a) {
    return std::clamp(static_cast<int>((s.position_m[i][a] - lo[a]) * inv_cell[a]), 0, dims[a] - 1);
  };
  for (size_t i = 0; i < n; ++i) {
    const int cx = cell_coord(i, 0), cy = cell_coord(i, 1), cz = cell_coord(i, 2);
    cell_of[i] = static_cast<uint32_t>((static_cast<size_t>(cz) * dims[1] + cy) * dims[0] + cx);
    ++cell_start[cell_of[i] + 1];
  }
  for (size_t c = 0; c < ncells; ++c) cell_start[c + 1] += cell_start[c];
  {
    std::vector<uint32_t> fill(cell_start.begin(), cell_start.end() - 1);
    for (size_t i = 0; i < n; ++i) in_cell[fill[cell_of[i]]++] = static_cast<uint32_t>(i);
  }

  std::vector<uint32_t> new_start(n + 1, 0);
  std::vector<uint32_t> new_partner;
  std::vector<Vec3> new_shear, new_rolling;
  const bool with_rolling = model.law.rolling();
  const bool clumped = !s.clump_of.empty();
  new_partner.reserve(nl.partner.size() + n);
  new_shear.reserve(nl.partner.size() + n);
  const bool have_old = nl.row_start.size() == n + 1;
  std::vector<uint32_t> row;

  for (size_t i = 0; i < n; ++i) {
    row.clear();
    const Vec3 pi = s.position_m[i];
    const double ri = s.radius_m[i];
    const int cx = cell_coord(i, 0), cy = cell_coord(i, 1), cz = cell_coord(i, 2);
    for (int z = std::max(0, cz - 1); z <= std::min(dims[2] - 1, cz + 1); ++z)
      for (int y = std::max(0, cy - 1); y <= std::min(dims[1] - 1, cy + 1); ++y)
        for (int x = std::max(0, cx - 1); x <= std::min(dims[0] - 1, cx + 1); ++x) {
          const size_t c = (static_cast<size_t>(z) * dims[1] + y) * dims[0] + x;
          for (uint32_t k = cell_start[c]; k < cell_start[c + 1]; ++k) {
            const uint32_t j = in_cell[k];
            if (j <= i) continue;
            if (clumped && s.clump_of[i] >= 0 && s.clump_of[i] == s.clump_of[j]) continue;  // one rigid body
            if (s.inv_mass[i] == 0.0 && s.inv_mass[j] == 0.0) continue;  // two fixed spheres never interact
            const double reach = ri + s.radius_m[j] + skin;
            if (norm2(s.position_m[j] - pi) < reach * reach) row.push_back(j);
          }
        }
    std::sort(row.begin(), row.end());
    // Carry the tangential history of pairs that were already listed (both rows ascending).
    uint32_t old_k = have_old ? nl.row_start[i] : 0;
    const uint32_t old_end = have_old ? nl.row_start[i + 1] : 0;
    for (uint32_t j : row) {
      while (old_k < old_end && nl.partner[old_k] < j) ++old_k;
      const bool kept = old_k < old_end && nl.partner[old_k] == j;
      new_partner.push_back(j);
      new_shear.push_back(kept ? nl.shear_force_n[old_k] : Vec3{});
      if (with_rolling) new_rolling.push_back(kept && !nl.rolling_moment_nm.empty() ? nl.rolling_moment_nm[old_k] : Vec3{});
    }
    new_start[i + 1] = static_cast<uint32_t>(new_partner.size());
  }

  nl.row_start = std::move(new_start);
  nl.partner = std::move(new_partner);
  nl.shear_force_n = std::move(new_shear);
  nl.rolling_moment_nm = std::move(new_rolling);
  nl.position_at_build = s.position_m;
  ++nl.builds;
}

}  // namespace demcal
