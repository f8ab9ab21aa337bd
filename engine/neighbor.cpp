// Neighbour search: uniform cell grids, one per size class (cell >= the class's largest diameter
// + skin), build a half Verlet list of pairs closer than r_i + r_j + skin; each particle searches
// every class's cells within r_i + that class's largest radius + skin. It is rebuilt only when some particle has moved
// more than skin/2 since the last build, so no contact can be missed in between. Work per build
// and per step is O(N).
#include <algorithm>
#include <cmath>

#include <omp.h>

#include "engine.hpp"

namespace demcal {

namespace {

// Radii within this factor share a grid; classes beyond the last are merged into it.
constexpr double kClassSpan = 3.0;
constexpr int kMaxClasses = 8;

// One size class binned in a uniform grid (cell >= the class's largest diameter + skin), by a
// counting sort of its particles into cells.
struct CellGrid {
  double rmax = 0;
  size_t members = 0;
  int dims[3] = {1, 1, 1};
  double inv_cell[3] = {1, 1, 1};
  Vec3 lo;
  std::vector<uint32_t> cell_start, in_cell;
  int coord(Vec3 p, int a) const { return std::clamp(static_cast<int>((p[a] - lo[a]) * inv_cell[a]), 0, dims[a] - 1); }
};

void bin_class(CellGrid& g, const State& s, const std::vector<uint8_t>& class_of, uint8_t c, Vec3 lo, Vec3 hi, double skin) {
  const double min_cell = 2.0 * g.rmax + skin;
  double extent[3], cells_wanted = 1;
  for (int a = 0; a < 3; ++a) {
    extent[a] = std::max(hi[a] - lo[a], 1e-12);
    cells_wanted *= std::max(1.0, extent[a] / min_cell);
  }
  // No more than ~4 cells per particle: a sample that flew apart must not allocate a huge grid.
  const double shrink = std::max(1.0, std::cbrt(cells_wanted / (4.0 * static_cast<double>(g.members) + 8.0)));
  for (int a = 0; a < 3; ++a) {
    g.dims[a] = std::max(1, static_cast<int>(extent[a] / min_cell / shrink));
    g.inv_cell[a] = g.dims[a] / extent[a] * (1.0 - 1e-12);
  }
  g.lo = lo;
  const size_t ncells = static_cast<size_t>(g.dims[0]) * g.dims[1] * g.dims[2];
  const size_t n = s.size();
  std::vector<uint32_t> cell_of(n);
  g.cell_start.assign(ncells + 1, 0);
  for (size_t i = 0; i < n; ++i) {
    if (class_of[i] != c) continue;
    const Vec3 p = s.position_m[i];
    cell_of[i] = static_cast<uint32_t>((static_cast<size_t>(g.coord(p, 2)) * g.dims[1] + g.coord(p, 1)) * g.dims[0] + g.coord(p, 0));
    ++g.cell_start[cell_of[i] + 1];
  }
  for (size_t k = 0; k < ncells; ++k) g.cell_start[k + 1] += g.cell_start[k];
  g.in_cell.resize(g.members);
  std::vector<uint32_t> fill(g.cell_start.begin(), g.cell_start.end() - 1);
  for (size_t i = 0; i < n; ++i)
    if (class_of[i] == c) g.in_cell[fill[cell_of[i]]++] = static_cast<uint32_t>(i);
}

}  // namespace

void build_neighbors(const Model& model, State& s) {
  const size_t n = s.size();
  NeighborList& nl = s.neighbors;
  const double skin = model.skin_m;

  Vec3 lo = s.position_m[0], hi = s.position_m[0];
  double rmin = s.radius_m[0];
  for (size_t i = 0; i < n; ++i) {
    for (int a = 0; a < 3; ++a) {
      lo[a] = std::min(lo[a], s.position_m[i][a]);
      hi[a] = std::max(hi[a], s.position_m[i][a]);
    }
    rmin = std::min(rmin, s.radius_m[i]);
  }
  // Size classes of radii within a factor kClassSpan, each binned in its own grid: a fouled
  // sample's fines would crowd hundreds to a cell sized for the ballast. One class, one grid.
  std::vector<CellGrid> classes;
  std::vector<uint8_t> class_of(n);
  for (size_t i = 0; i < n; ++i) {
    const int c = std::min(kMaxClasses - 1, static_cast<int>(std::log(s.radius_m[i] / rmin) / std::log(kClassSpan)));
    if (static_cast<int>(classes.size()) <= c) classes.resize(static_cast<size_t>(c) + 1);
    class_of[i] = static_cast<uint8_t>(c);
    classes[static_cast<size_t>(c)].rmax = std::max(classes[static_cast<size_t>(c)].rmax, s.radius_m[i]);
    ++classes[static_cast<size_t>(c)].members;
  }
  for (size_t c = 0; c < classes.size(); ++c)
    if (classes[c].members) bin_class(classes[c], s, class_of, static_cast<uint8_t>(c), lo, hi, skin);
  // Rows in parallel: each thread lists a contiguous block of rows into its own buffers, and the
  // blocks are joined in row order, so the list is the same for every thread count.
  const bool with_rolling = model.law.rolling();
  const bool clumped = !s.clump_of.empty();
  const bool have_old = nl.row_start.size() == n + 1;
  struct Block {
    size_t first_row = 0, end_row = 0;
    std::vector<uint32_t> row_length, partner;
    std::vector<Vec3> shear, rolling;
  };
  const int threads = std::max(1, model.threads);
  std::vector<Block> blocks(static_cast<size_t>(threads));
#pragma omp parallel num_threads(threads) if (threads > 1)
  {
    const size_t t = static_cast<size_t>(omp_get_thread_num()), nt = static_cast<size_t>(omp_get_num_threads());
    Block& b = blocks[t];
    b.first_row = n * t / nt, b.end_row = n * (t + 1) / nt;
    const size_t old_pairs = have_old ? nl.row_start[b.end_row] - nl.row_start[b.first_row] : 0;
    b.partner.reserve(old_pairs + (b.end_row - b.first_row));
    b.shear.reserve(old_pairs + (b.end_row - b.first_row));
    std::vector<uint32_t> row;
    for (size_t i = b.first_row; i < b.end_row; ++i) {
      row.clear();
      const Vec3 pi = s.position_m[i];
      const double ri = s.radius_m[i];
      for (const CellGrid& g : classes) {
        if (!g.members) continue;
        // Cells within reach of i: r_i + the class's largest radius + skin (at most the grid).
        const double class_reach = ri + g.rmax + skin;
        int c0[3], c1[3];
        for (int a = 0; a < 3; ++a) {
          const int span = static_cast<int>(std::min<double>(g.dims[a], std::ceil(class_reach * g.inv_cell[a])));
          const int ca = g.coord(pi, a);
          c0[a] = std::max(0, ca - span), c1[a] = std::min(g.dims[a] - 1, ca + span);
        }
        for (int z = c0[2]; z <= c1[2]; ++z)
          for (int y = c0[1]; y <= c1[1]; ++y)
            for (int x = c0[0]; x <= c1[0]; ++x) {
              const size_t c = (static_cast<size_t>(z) * g.dims[1] + y) * g.dims[0] + x;
              for (uint32_t k = g.cell_start[c]; k < g.cell_start[c + 1]; ++k) {
                const uint32_t j = g.in_cell[k];
                if (j <= i) continue;
                if (clumped && s.clump_of[i] >= 0 && s.clump_of[i] == s.clump_of[j]) continue;  // one rigid body
                if (s.inv_mass[i] == 0.0 && s.inv_mass[j] == 0.0) continue;  // two fixed spheres never interact
                const double reach = ri + s.radius_m[j] + skin;
                if (norm2(s.position_m[j] - pi) < reach * reach) row.push_back(j);
              }
            }
      }
      std::sort(row.begin(), row.end());
      // Carry the tangential history of pairs that were already listed (both rows ascending).
      uint32_t old_k = have_old ? nl.row_start[i] : 0;
      const uint32_t old_end = have_old ? nl.row_start[i + 1] : 0;
      for (uint32_t j : row) {
        while (old_k < old_end && nl.partner[old_k] < j) ++old_k;
        const bool kept = old_k < old_end && nl.partner[old_k] == j;
        b.partner.push_back(j);
        b.shear.push_back(kept ? nl.shear_force_n[old_k] : Vec3{});
        if (with_rolling) b.rolling.push_back(kept && !nl.rolling_moment_nm.empty() ? nl.rolling_moment_nm[old_k] : Vec3{});
      }
      b.row_length.push_back(static_cast<uint32_t>(row.size()));
    }
  }

  std::vector<uint32_t> new_start(n + 1, 0);
  size_t pairs = 0;
  for (const Block& b : blocks) {
    for (size_t r = 0; r < b.row_length.size(); ++r) new_start[b.first_row + r + 1] = new_start[b.first_row + r] + b.row_length[r];
    pairs += b.partner.size();
  }
  std::vector<uint32_t> new_partner;
  std::vector<Vec3> new_shear, new_rolling;
  if (blocks.size() == 1) {  // one thread: no copy (the list's peak memory stays that of a serial build)
    new_partner = std::move(blocks[0].partner), new_shear = std::move(blocks[0].shear), new_rolling = std::move(blocks[0].rolling);
  } else {
    // The old list has given its history to the blocks: free it first, and each block once copied,
    // so that the peak stays two lists, as on one thread (not the old list, the blocks and the new).
    nl.partner = {}, nl.shear_force_n = {}, nl.rolling_moment_nm = {};
    new_partner.reserve(pairs);
    new_shear.reserve(pairs);
    if (with_rolling) new_rolling.reserve(pairs);
    for (Block& b : blocks) {
      new_partner.insert(new_partner.end(), b.partner.begin(), b.partner.end());
      new_shear.insert(new_shear.end(), b.shear.begin(), b.shear.end());
      new_rolling.insert(new_rolling.end(), b.rolling.begin(), b.rolling.end());
      b = Block{};
    }
  }

  nl.row_start = std::move(new_start);
  nl.partner = std::move(new_partner);
  nl.shear_force_n = std::move(new_shear);
  nl.rolling_moment_nm = std::move(new_rolling);
  nl.position_at_build = s.position_m;
  ++nl.builds;
  if (model.threads > 1) {
    build_gather_lists(nl, n, model.threads);
  } else {  // the one-thread force stage scatters and needs none of them
    nl.gather_blocks = 0;
    nl.gathered = {}, nl.incoming_start = {}, nl.incoming_pair = {}, nl.share_of_pair = {};
    nl.pair_touching = {}, nl.pair_normal_force_n = {}, nl.pair_share = {};
  }
}

void build_gather_lists(NeighborList& nl, size_t n, int blocks) {
  const size_t pairs = nl.partner.size();
  nl.gather_blocks = blocks;
  // gather_slot: 0 for a scattered particle, else 1 + its index in nl.gathered.
  std::vector<uint32_t> gather_slot(n, 0);
  for (int b = 0; b < blocks; ++b) {
    const size_t end = row_block_begin(n, b + 1, blocks);
    for (size_t k = nl.row_start[row_block_begin(n, b, blocks)]; k < nl.row_start[end]; ++k)
      if (nl.partner[k] >= end) gather_slot[nl.partner[k]] = 1;
  }
  nl.gathered.clear();
  for (size_t j = 0; j < n; ++j)
    if (gather_slot[j]) nl.gathered.push_back(static_cast<uint32_t>(j)), gather_slot[j] = static_cast<uint32_t>(nl.gathered.size());
  // The incoming pairs of each gathered particle, by a counting sort over the slots in ascending order.
  const size_t g = nl.gathered.size();
  nl.incoming_start.assign(g + 1, 0);
  for (uint32_t j : nl.partner)
    if (gather_slot[j]) ++nl.incoming_start[gather_slot[j]];
  for (size_t m = 0; m < g; ++m) nl.incoming_start[m + 1] += nl.incoming_start[m];
  nl.incoming_pair.resize(nl.incoming_start[g]);
  nl.share_of_pair.assign(pairs, NeighborList::kNoShare);
  std::vector<uint32_t> fill(nl.incoming_start.begin(), nl.incoming_start.end() - 1);
  for (size_t k = 0; k < pairs; ++k) {
    const uint32_t slot = gather_slot[nl.partner[k]];
    if (!slot) continue;
    const uint32_t m = fill[slot - 1]++;
    nl.incoming_pair[m] = static_cast<uint32_t>(k);
    nl.share_of_pair[k] = m;
  }
  nl.pair_share.resize(nl.incoming_pair.size());
  nl.pair_touching.assign(pairs, 0);
  nl.pair_normal_force_n.resize(pairs);
}

}  // namespace demcal
