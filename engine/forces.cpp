// Force stage: particle-particle contacts over the Verlet list, then particle-wall contacts. The
// loops are written once and instantiated per contact law (contact_law.hpp); with_contact_law at
// the bottom is the only place that names the laws. Rolling resistance (contact_rolling.hpp) is a
// sub-model of every law: its moment is updated after the law's pair force, from the law's ks.
//
// Bit-identical for every thread count (Model::threads). One thread walks the rows and scatters:
// pair k of row i adds its force to i's row sum and subtracts it from force[j] at once, then the
// row sum (its pairs in row order, then its walls) is added to force[i]. Per-thread force arrays
// summed at the end would change the bits with the count (design/SCALE.md 2a measured it). With T
// threads the rows are cut into T blocks, and the scatter's order is kept exactly:
// 1. parallel over blocks: a block's rows scatter into the block's own particles as one thread
//    would, except into "gathered" particles (those that rows of an earlier block list: the few
//    near a block's start), whose pair shares go to buffers, and whose row sum is kept apart;
// 2. parallel over gathered particles: the buffered shares in slot order, then the row sum: again
//    the scatter's order, so its bits;
// 3. one thread, in particle order: the sums over all particles (each wall's force and stiffness,
//    the contact statistics), cheap beside pass 1 (six comparisons per particle).
// The golden runs pin every path and thread count to the same hashes (tests/test_golden.cpp).
#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <type_traits>

#include "contact_hertz_mindlin.hpp"
#include "contact_linear.hpp"
#include "contact_rolling.hpp"
#include "engine.hpp"
#include "pair_kernels.hpp"
#include "sphere_advance.hpp"

namespace demcal {

namespace {

// Everything a pass reads and writes, taken from the State once.
struct ForceArrays {
  size_t n;
  uint32_t pairs;
  double dt, tan_phi, eta;
  Vec3* force;
  Vec3* torque;
  const Vec3* pos;
  const Vec3* vel;
  const Vec3* ang;
  const double* rad;
  const uint32_t* start;
  const uint32_t* partner;
  Vec3* shear;
  Vec3* rolling;  // null without rolling resistance
  bool rolling_constant;       // yade_mindlin: kr is rolling_kr for every pair; relative: the law's
  double rolling_kr;
  Vec3* wall_rolling;          // six per sphere (State::wall_rolling_moment_nm); null unless rolling_at_walls
  // Per sphere its material class, null with one material (Model::extra_materials empty); then
  // every pair takes the single-material path, bit for bit what it was before classes existed.
  const uint8_t* material;
  double class_tan[kMaxMaterials];  // tan(phi) per class: class 0 the State's (switched), others fixed
  double wall_lo[3], wall_hi[3];
  const WallBlock* wall_blocks;  // Walls::blocks; none (count 0) in the triaxial cell
  int wall_block_count;

  ForceArrays(const Model& model, State& s)
      : n(s.size()), pairs(static_cast<uint32_t>(s.neighbors.partner.size())), dt(model.dt_s), tan_phi(s.friction_tan), eta(s.rolling_friction), force(s.force_n.data()),
        torque(s.torque_nm.data()), pos(s.position_m.data()), vel(s.velocity_m_s.data()),
        ang(s.angular_velocity.data()), rad(s.radius_m.data()), start(s.neighbors.row_start.data()),
        partner(s.neighbors.partner.data()), shear(s.neighbors.shear_force_n.data()),
        // build_neighbors carries a rolling moment per pair when the law has rolling stiffness.
        rolling(model.law.rolling() ? s.neighbors.rolling_moment_nm.data() : nullptr),
        rolling_constant(model.law.rolling_convention == RollingConvention::yade_mindlin),
        rolling_kr(model.law.rolling_stiffness_nm_per_rad),
        wall_rolling(model.law.rolling_at_walls() ? s.wall_rolling_moment_nm.data() : nullptr),
        material(model.extra_materials.empty() || s.material_class.empty() ? nullptr : s.material_class.data()),
        class_tan{s.friction_tan}, wall_blocks(s.walls.blocks.data()), wall_block_count(static_cast<int>(s.walls.blocks.size())) {
    // touch_blocks fills a fixed array of kMaxWallBlocks: more blocks is a protocol's bug, refused here.
    if (s.walls.blocks.size() > static_cast<size_t>(kMaxWallBlocks)) throw std::logic_error("more wall blocks than kMaxWallBlocks");
    for (size_t c = 0; c < model.extra_materials.size(); ++c) class_tan[c + 1] = model.extra_materials[c].friction_tan;
    for (int a = 0; a < 3; ++a) wall_lo[a] = s.walls.position_m[2 * a], wall_hi[a] = s.walls.position_m[2 * a + 1];
  }
};

// Sums over all particles, in particle order.
struct ContactSums {
  double wall_force[6] = {0, 0, 0, 0, 0, 0}, wall_k[6] = {0, 0, 0, 0, 0, 0};
  Vec3 block_force[kMaxWallBlocks];
  double sum_contact_force = 0;
  long contacts_pp = 0, contacts_pw = 0;

  void add_pair(double fn, Vec3 shear) {
    sum_contact_force += std::sqrt(fn * fn + norm2(shear));
    ++contacts_pp;
  }
  void store(State& s, bool with_stats) const {
    for (int k = 0; k < 6; ++k) s.walls.force_n[k] = wall_force[k], s.walls.contact_stiffness[k] = wall_k[k];
    for (size_t b = 0; b < s.walls.blocks.size(); ++b) s.walls.blocks[b].force_n = block_force[b];
    if (with_stats) {
      s.stats.sum_contact_force_n = sum_contact_force;
      s.stats.contacts_pp = contacts_pp;
      s.stats.contacts_pw = contacts_pw;
    }
  }
};

// Spheres marked wall-free (a heap's floor carpet, which reaches beyond the side walls) meet none.
inline bool meets_walls(const State& s, size_t i) { return s.wall_free.empty() || !s.wall_free[i]; }

// The law's wall force on sphere i at this overlap, of its own material.
template <class Law, bool kClasses>
inline WallContact wall_force_of(const Law& law, const ForceArrays& a, size_t i, double overlap) {
  return kClasses && a.material[i] ? law.wall_of(a.material[i], a.rad[i], overlap) : law.wall(a.rad[i], overlap);
}

// Sphere i at position p against the six walls (frictionless planes, normal force only, from the
// law's wall function) and the wall blocks: adds the forces to fi and, when sums is given, to the
// walls' sums. Returns whether it touches any.
template <class Law, bool kClasses>
inline bool wall_contacts(const Law& law, const ForceArrays& a, size_t i, Vec3 p, Vec3& fi, ContactSums* sums, bool with_stats) {
  const double ri = a.rad[i];
  bool touched = false;
  for (int w = 0; w < 6; ++w) {
    const int axis = w / 2;
    const double gap = w % 2 == 0 ? p[axis] - a.wall_lo[axis] : a.wall_hi[axis] - p[axis];
    if (gap >= ri) continue;
    touched = true;
    const WallContact c = wall_force_of<Law, kClasses>(law, a, i, ri - gap);
    fi[axis] += w % 2 == 0 ? c.force_n : -c.force_n;  // the low wall pushes along +axis, the high one along -axis
    if (!sums) continue;
    sums->wall_force[w] += c.force_n;
    sums->wall_k[w] += c.stiffness_n_m;
    if (with_stats) sums->sum_contact_force += c.force_n, ++sums->contacts_pw;
  }
  if (a.wall_block_count == 0) return touched;
  BlockTouch touch[kMaxWallBlocks];
  const int m = touch_blocks(a.wall_blocks, a.wall_block_count, p, ri, touch);
  for (int q = 0; q < m; ++q) {
    const WallContact c = wall_force_of<Law, kClasses>(law, a, i, touch[q].overlap_m);
    const Vec3 f = c.force_n * touch[q].normal;
    fi += f;
    if (!sums) continue;
    sums->block_force[touch[q].block] -= f;
    if (with_stats) sums->sum_contact_force += c.force_n, ++sums->contacts_pw;
  }
  return touched || m > 0;
}

// The partner of pair k + kPrefetchPairs, requested into cache while pair k is computed. Partners
// ascend along the Morton curve but jump at its block boundaries, and at 50,000 spheres those jumps
// miss the 1 MB L2; asking for all six of the partner's arrays raised the one-thread rate there by
// about 15 % and left 1000 spheres unchanged (docs/validation/throughput.md). Prefetches change no result.
// Forced inline: a plain inline function holding only prefetches is judged free of side effects by
// GCC 12, and its calls are deleted (the binary then had no prefetch instruction at all).
constexpr uint32_t kPrefetchPairs = 32;
[[gnu::always_inline]] inline void prefetch_partner(const ForceArrays& a, uint32_t k) {
  if (k + kPrefetchPairs >= a.pairs) return;
  const uint32_t ahead = a.partner[k + kPrefetchPairs];
  __builtin_prefetch(&a.pos[ahead]);
  __builtin_prefetch(&a.rad[ahead]);
  __builtin_prefetch(&a.vel[ahead]);
  __builtin_prefetch(&a.ang[ahead]);
  __builtin_prefetch(&a.force[ahead], 1);
  __builtin_prefetch(&a.torque[ahead], 1);
}

// With the pairs computed ahead (a SIMD kernel), only the partner's sums remain to fetch.
[[gnu::always_inline]] inline void prefetch_partner_sums(const ForceArrays& a, uint32_t k) {
  if (k + kPrefetchPairs >= a.pairs) return;
  const uint32_t ahead = a.partner[k + kPrefetchPairs];
  __builtin_prefetch(&a.force[ahead], 1);
  __builtin_prefetch(&a.torque[ahead], 1);
}

// Listed pair k = (i, partner[k]): false when it does not touch (its history is then cleared);
// else its forces, with its shear spring and rolling moment updated in their slots.
// Forced inline: it is the inner loop's body, and GCC's size limit otherwise makes it a call (with
// spills) once the one-thread pass also advances the spheres (callgrind: +8 % instructions).
template <class Law, bool kClasses>
[[gnu::always_inline]] inline bool pair_contact(const Law& law, const Model& model, const ForceArrays& a, size_t i, uint32_t k, PairResult& c) {
  const uint32_t j = a.partner[k];
  const Vec3 d = a.pos[j] - a.pos[i];
  const double ri = a.rad[i], rr = ri + a.rad[j];
  const double dist2 = norm2(d);
  if (dist2 >= rr * rr) {
    // A new contact starts with no tangential spring. Written only when needed, so that the many
    // listed pairs that do not touch cost no store.
    Vec3& shear = a.shear[k];
    if (shear.x != 0.0 || shear.y != 0.0 || shear.z != 0.0) shear = Vec3{};
    if (a.rolling) a.rolling[k] = Vec3{};
    return false;
  }
  const double dist = std::sqrt(dist2);
  if (!kClasses || (a.material[i] | a.material[j]) == 0) {
    c = law.pair(a.tan_phi, a.dt, ri, a.rad[j], d, dist, a.vel[i], a.vel[j], a.ang[i], a.ang[j], a.shear[k]);
  } else {  // the smaller friction angle of the two materials (YADE's default)
    const int ci = a.material[i], cj = a.material[j];
    c = law.pair_between(ci, cj, std::min(a.class_tan[ci], a.class_tan[cj]), a.dt, ri, a.rad[j], d, dist, a.vel[i],
                         a.vel[j], a.ang[i], a.ang[j], a.shear[k]);
  }
  if (a.rolling) {
    const double rj = a.rad[j];
    const double kr = a.rolling_constant ? a.rolling_kr : law.relative_rolling_stiffness(ri, rj, dist);
    update_rolling_moment(kr, a.eta * c.normal_force_n * rolling_limit_lever_m(model.law, ri, rj), a.dt, (1.0 / dist) * d,
                          a.ang[i], a.ang[j], a.rolling[k]);
  }
  return true;
}

// YADE's Mindlin convention turns the rolling moment at the six walls' contacts too (a wall is the
// pair's other body, at rest, and the lever the sphere's radius): updates sphere i's six slots (a
// wall it does not touch clears its slot) and returns their sum, the torque on i. Wall blocks carry
// none (the shear box refuses the convention).
template <class Law, bool kClasses>
inline Vec3 wall_rolling_moments(const Law& law, const ForceArrays& a, size_t i) {
  const double ri = a.rad[i];
  Vec3* slot = a.wall_rolling + 6 * i;
  Vec3 total{};
  for (int w = 0; w < 6; ++w) {
    const int axis = w / 2;
    const double gap = w % 2 == 0 ? a.pos[i][axis] - a.wall_lo[axis] : a.wall_hi[axis] - a.pos[i][axis];
    if (gap >= ri) {
      slot[w] = Vec3{};
      continue;
    }
    Vec3 n{};  // from the sphere to the wall
    n[axis] = w % 2 == 0 ? -1.0 : 1.0;
    const WallContact c = wall_force_of<Law, kClasses>(law, a, i, ri - gap);
    update_rolling_moment(a.rolling_kr, a.eta * c.force_n * ri, a.dt, n, a.ang[i], Vec3{}, slot[w]);
    total += slot[w];
  }
  return total;
}

// Whether a pass may take its pairs from a SIMD kernel (pair_kernels.hpp): the linear or
// Hertz-Mindlin law, spheres of one material, and a kernel in use.
template <class Law, bool kClasses>
bool batched_pairs() {
  if constexpr ((std::is_same_v<Law, LinearContact> || std::is_same_v<Law, HertzMindlinContact>) && !kClasses)
    return pair_kernel() != PairKernel::scalar;
  return false;
}

// The law's own part of the kernel's inputs; the relative rolling spring's factor is what
// relative_rolling_stiffness multiplies the law's stiffness by (before R1 R2).
PairInputs pair_inputs(const LinearContact& law) {
  PairInputs in{};
  in.hertz_mindlin = false, in.young_pa = law.law.young_pa, in.stiffness_ratio = law.law.stiffness_ratio;
  in.rolling_factor = law.law.rolling_stiffness * law.law.stiffness_ratio;
  return in;
}
PairInputs pair_inputs(const HertzMindlinContact& law) {
  PairInputs in{};
  in.hertz_mindlin = true, in.effective_young_pa = law.moduli.effective_young_pa, in.effective_shear_pa = law.moduli.effective_shear_pa;
  in.rolling_factor = law.alpha;
  return in;
}
template <class Law>
PairInputs pair_inputs_of(const Law& law, const ForceArrays& a) {
  PairInputs in = pair_inputs(law);
  in.pos = a.pos, in.vel = a.vel, in.ang = a.ang, in.rad = a.rad, in.partner = a.partner, in.shear = a.shear, in.pairs = a.pairs;
  in.tan_phi = a.tan_phi, in.dt = a.dt;
  in.rolling = a.rolling, in.rolling_constant = a.rolling_constant, in.rolling_kr = a.rolling_kr, in.rolling_eta = a.eta;
  return in;
}

// The rows from `first` whose pair slots fit one batch: returns the end row (first itself when row
// `first` alone is longer than a batch), and when it has rows, the batch's pairs computed.
size_t compute_batch(const PairInputs& in, const ForceArrays& a, size_t first, size_t end_limit, PairBatch& batch) {
  const uint32_t k0 = a.start[first];
  size_t end = first;
  while (end < end_limit && a.start[end + 1] - k0 <= kPairBatchSlots) ++end;
  if (end == first) return first;
  for (size_t r = first; r < end; ++r)
    for (uint32_t k = a.start[r]; k < a.start[r + 1]; ++k) batch.row[k - k0] = static_cast<uint32_t>(r);
  law_pairs(in, k0, a.start[end] - k0, batch);
  return end;
}

// Pair slot k's result from the batch that starts at slot k0; false when it does not touch.
inline bool batched_result(const PairBatch& batch, uint32_t k0, uint32_t k, PairResult& c) {
  const uint32_t b = k - k0;
  if (!batch.touching[b]) return false;
  c.force_on_i = {batch.force_on_i[0][b], batch.force_on_i[1][b], batch.force_on_i[2][b]};
  c.torque_i = {batch.torque_i[0][b], batch.torque_i[1][b], batch.torque_i[2][b]};
  c.torque_j = {batch.torque_j[0][b], batch.torque_j[1][b], batch.torque_j[2][b]};
  c.normal_force_n = batch.normal_force_n[b];
  return true;
}

// With advance_spheres, each free sphere is advanced once its row has completed its force (no later
// row lists it), and the largest squared move is returned; else 0. With a SIMD kernel the pairs
// of a run of rows are computed first and then added row by row, in the scalar loop's order: a
// row's pairs read only spheres at or after its own, which no earlier row's advance has moved.
template <class Law, bool kClasses>
double scatter_pass(const Law& law, const Model& model, State& s, bool with_stats, bool advance_spheres) {
  const ForceArrays a(model, s);
  const SphereAdvance advance(model, s);
  const bool clumped = !s.clump_of.empty();
  const bool walls_roll = a.wall_rolling != nullptr;  // a local, so that the row loop keeps it in a register
  double max_disp2 = 0;
  ContactSums sums;
  for (size_t i = 0; i < a.n; ++i) a.force[i] = Vec3{}, a.torque[i] = Vec3{};
  const bool batched = batched_pairs<Law, kClasses>();
  PairBatch batch;
  const PairInputs in = batched ? pair_inputs_of(law, a) : PairInputs{};
  size_t batch_first = 0, batch_end = 0;  // rows [batch_first, batch_end) have their pairs in batch
  uint32_t k0 = 0;
  const auto free_sphere = [&](size_t i) { return !clumped || s.clump_of[i] < 0; };
  for (size_t i = 0; i < a.n; ++i) {
    if (batched && i >= batch_end) batch_first = i, k0 = a.start[i], batch_end = compute_batch(in, a, i, a.n, batch);
    const bool from_batch = i < batch_end;
    Vec3 fi{}, ti{};
    for (uint32_t k = a.start[i]; k < a.start[i + 1]; ++k) {
      PairResult c;
      if (from_batch) {
        prefetch_partner_sums(a, k);
        if (!batched_result(batch, k0, k, c)) continue;
      } else {
        prefetch_partner(a, k);
        if (!pair_contact<Law, kClasses>(law, model, a, i, k, c)) continue;
      }
      const uint32_t j = a.partner[k];
      fi += c.force_on_i;
      ti += c.torque_i;
      a.force[j] -= c.force_on_i;
      a.torque[j] += c.torque_j;
      if (a.rolling) ti += a.rolling[k], a.torque[j] -= a.rolling[k];
      if (with_stats) sums.add_pair(c.normal_force_n, a.shear[k]);
    }
    if (meets_walls(s, i)) {
      wall_contacts<Law, kClasses>(law, a, i, a.pos[i], fi, &sums, with_stats);
      if (walls_roll) ti += wall_rolling_moments<Law, kClasses>(law, a, i);
    }
    a.force[i] += fi;
    a.torque[i] += ti;
    if (!advance_spheres) continue;
    if (!from_batch) {
      if (free_sphere(i)) take_max(max_disp2, advance(i));
    } else if (i + 1 == batch_end) {
      // A batch's spheres are advanced together once its last row is added: no row of the batch
      // reads a sphere before its own, and a tight loop of independent advances overlaps in the
      // CPU where one advance between two rows waits on the sums just stored.
      for (size_t r = batch_first; r < batch_end; ++r)
        if (free_sphere(r)) take_max(max_disp2, advance_sphere_simd(advance, r));
    }
  }
  sums.store(s, with_stats);
  return max_disp2;
}

// With advance_spheres, each free sphere is advanced as soon as its force is complete: in pass 1
// after its row unless it is gathered (no other block's row reads it then), in pass 2 after its
// shares. Pass 3 then sums the wall forces from the positions the force stage saw, recorded in
// pass 1 for the spheres that touch a wall. Returns the largest squared move, else 0.
template <class Law, bool kClasses>
double threaded_pass(const Law& law, const Model& model, State& s, bool with_stats, bool advance_spheres) {
  NeighborList& nl = s.neighbors;
  // The list may have been built on one thread (a sample is prepared before its run's threads are set).
  if (nl.gather_blocks != model.threads || nl.pair_touching.size() != nl.partner.size())
    build_gather_lists(nl, s.size(), model.threads);
  const ForceArrays a(model, s);
  const SphereAdvance advance(model, s);
  const bool clumped = !s.clump_of.empty();
  const bool walls_roll = a.wall_rolling != nullptr;
  const uint32_t* share_of_pair = nl.share_of_pair.data();
  PairShare* share = nl.pair_share.data();
  uint8_t* touching = nl.pair_touching.data();
  double* pair_fn = nl.pair_normal_force_n.data();
  const int blocks = model.threads;
  nl.block_wall_touchers.resize(static_cast<size_t>(blocks));
  std::vector<double> block_max_disp2(static_cast<size_t>(blocks), 0.0);
  const bool batched = batched_pairs<Law, kClasses>();
  const PairInputs in = batched ? pair_inputs_of(law, a) : PairInputs{};

  // Pass 1: row blocks. A block's rows scatter into the block's own particles, except into gathered
  // ones (which rows of earlier blocks list), whose pair shares are buffered instead.
#pragma omp parallel for schedule(static, 1) num_threads(blocks)
  for (int b = 0; b < blocks; ++b) {
    const size_t first = row_block_begin(a.n, b, blocks), end = row_block_begin(a.n, b + 1, blocks);
    std::vector<WallToucher>& touchers = nl.block_wall_touchers[static_cast<size_t>(b)];
    touchers.clear();
    for (size_t i = first; i < end; ++i) a.force[i] = Vec3{}, a.torque[i] = Vec3{};
    // The block's gathered particles, walked along with the rows.
    const uint32_t* next_gathered = std::lower_bound(nl.gathered.data(), nl.gathered.data() + nl.gathered.size(), first);
    // As in scatter_pass: a row's pairs read only spheres that pass 1 advances after its row, or
    // pass 2 (the gathered ones), so a run of rows may be computed before any is added.
    PairBatch batch;
    size_t batch_first = first, batch_end = first;
    uint32_t k0 = 0;
    const uint32_t* gathered_end = nl.gathered.data() + nl.gathered.size();
    const uint32_t* batch_gathered = next_gathered;  // the first gathered particle at or after batch_first
    for (size_t i = first; i < end; ++i) {
      if (batched && i >= batch_end) {
        batch_first = i, k0 = a.start[i], batch_end = compute_batch(in, a, i, end, batch);
        batch_gathered = next_gathered;
      }
      const bool i_gathered = next_gathered != gathered_end && *next_gathered == i;
      if (i_gathered) ++next_gathered;
      const bool from_batch = i < batch_end;
      Vec3 fi{}, ti{};
      for (uint32_t k = a.start[i]; k < a.start[i + 1]; ++k) {
        PairResult c;
        if (from_batch) {
          prefetch_partner_sums(a, k);
          touching[k] = batched_result(batch, k0, k, c);
        } else {
          prefetch_partner(a, k);
          touching[k] = pair_contact<Law, kClasses>(law, model, a, i, k, c);
        }
        if (!touching[k]) continue;
        if (with_stats) pair_fn[k] = c.normal_force_n;
        fi += c.force_on_i;
        ti += c.torque_i;
        if (share_of_pair[k] != NeighborList::kNoShare) {
          share[share_of_pair[k]] = {c.force_on_i, c.torque_j};
          if (a.rolling) ti += a.rolling[k];
        } else {
          const uint32_t j = a.partner[k];
          a.force[j] -= c.force_on_i;
          a.torque[j] += c.torque_j;
          if (a.rolling) ti += a.rolling[k], a.torque[j] -= a.rolling[k];
        }
      }
      if (meets_walls(s, i) && wall_contacts<Law, kClasses>(law, a, i, a.pos[i], fi, nullptr, false))
        touchers.push_back({static_cast<uint32_t>(i), a.pos[i]});
      if (walls_roll && meets_walls(s, i)) ti += wall_rolling_moments<Law, kClasses>(law, a, i);
      if (i_gathered) {  // its row sum, added after its shares in pass 2 (stored as is: 0 + x is not x for x = -0)
        a.force[i] = fi;
        a.torque[i] = ti;
      } else {
        a.force[i] += fi;
        a.torque[i] += ti;
        if (advance_spheres && !from_batch && (!clumped || s.clump_of[i] < 0)) take_max(block_max_disp2[static_cast<size_t>(b)], advance(i));
      }
      // As in scatter_pass, a batch's spheres are advanced together after its last row, the
      // gathered ones excepted (pass 2 advances them).
      if (advance_spheres && from_batch && i + 1 == batch_end) {
        const uint32_t* g = batch_gathered;
        for (size_t r = batch_first; r < batch_end; ++r) {
          if (g != gathered_end && *g == r) {
            ++g;
            continue;
          }
          if (!clumped || s.clump_of[r] < 0) take_max(block_max_disp2[static_cast<size_t>(b)], advance_sphere_simd(advance, r));
        }
      }
    }
  }
  double max_disp2 = 0;
  for (double d2 : block_max_disp2) take_max(max_disp2, d2);

  // Pass 2: each gathered particle adds its buffered shares in slot order, then its row sum.
  const long gathered = static_cast<long>(nl.gathered.size());
#pragma omp parallel num_threads(blocks)
  {
    double thread_max = 0;
#pragma omp for schedule(static) nowait
    for (long g = 0; g < gathered; ++g) {
      const uint32_t j = nl.gathered[g];
      Vec3 f{}, t{};
      for (uint32_t m = nl.incoming_start[g]; m < nl.incoming_start[g + 1]; ++m) {
        const uint32_t k = nl.incoming_pair[m];
        if (!touching[k]) continue;
        f -= share[m].force_on_i_n;
        t += share[m].torque_j_nm;
        if (a.rolling) t -= a.rolling[k];
      }
      a.force[j] = f + a.force[j];
      a.torque[j] = t + a.torque[j];
      if (advance_spheres && (!clumped || s.clump_of[j] < 0)) take_max(thread_max, batched ? advance_sphere_simd(advance, j) : advance(j));
    }
#pragma omp critical(demcal_force_stage_max)
    take_max(max_disp2, thread_max);
  }

  // Pass 3: the sums, in particle order (the touchers are in it: blocks in order, rows in order).
  ContactSums sums;
  Vec3 unused{};
  auto block = nl.block_wall_touchers.begin();
  auto toucher = block->begin();
  auto sum_walls_of = [&](size_t i) {
    while (block != nl.block_wall_touchers.end() && toucher == block->end())
      if (++block != nl.block_wall_touchers.end()) toucher = block->begin();
    if (block == nl.block_wall_touchers.end() || toucher->i != i) return;
    wall_contacts<Law, kClasses>(law, a, i, toucher->position_m, unused, &sums, with_stats);
    ++toucher;
  };
  if (with_stats) {
    for (size_t i = 0; i < a.n; ++i) {
      for (uint32_t k = a.start[i]; k < a.start[i + 1]; ++k)
        if (touching[k]) sums.add_pair(pair_fn[k], a.shear[k]);
      sum_walls_of(i);
    }
  } else {
    for (const std::vector<WallToucher>& in_block : nl.block_wall_touchers)
      for (const WallToucher& w : in_block) wall_contacts<Law, kClasses>(law, a, w.i, w.position_m, unused, &sums, false);
  }
  sums.store(s, with_stats);
  return max_disp2;
}

// Returns the largest squared move of the spheres it advanced (0 without advance_spheres).
template <class Law, bool kClasses>
double contact_pass(const Law& law, const Model& model, State& s, bool with_stats, bool advance_spheres) {
  return model.threads > 1 ? threaded_pass<Law, kClasses>(law, model, s, with_stats, advance_spheres)
                           : scatter_pass<Law, kClasses>(law, model, s, with_stats, advance_spheres);
}

template <class Law, bool kClasses>
ContactList contacts_of(const Law& law, const Model& model, const State& s) {
  // A copy of the pair histories, advanced by a zero increment: the forces of the current
  // configuration, and the State untouched.
  NeighborList nl;
  nl.row_start = s.neighbors.row_start;
  nl.partner = s.neighbors.partner;
  nl.shear_force_n = s.neighbors.shear_force_n;
  if (model.law.rolling()) nl.rolling_moment_nm = s.neighbors.rolling_moment_nm;
  Model frozen = model;
  frozen.dt_s = 0.0;
  ForceArrays a(frozen, const_cast<State&>(s));  // reads only; the histories are the copies' below
  a.start = nl.row_start.data(), a.partner = nl.partner.data(), a.shear = nl.shear_force_n.data();
  a.rolling = model.law.rolling() ? nl.rolling_moment_nm.data() : nullptr;
  a.wall_rolling = nullptr;  // the list holds forces; the walls' moments are not among them
  ContactList out;
  for (size_t i = 0; i < a.n; ++i) {
    for (uint32_t k = a.start[i]; k < a.start[i + 1]; ++k) {
      PairResult c;
      if (!pair_contact<Law, kClasses>(law, frozen, a, i, k, c)) continue;
      const uint32_t j = a.partner[k];
      const Vec3 d = a.pos[j] - a.pos[i];
      out.pairs.push_back({static_cast<uint32_t>(i), j, (1.0 / norm(d)) * d, c.normal_force_n, -c.force_on_i});
    }
    if (!meets_walls(s, i)) continue;
    for (int w = 0; w < 6; ++w) {  // one wall at a time: the others moved out of reach
      Vec3 single{};
      ForceArrays one = a;
      one.wall_block_count = 0;
      for (int other = 0; other < 3; ++other) one.wall_lo[other] = -INFINITY, one.wall_hi[other] = INFINITY;
      const int axis = w / 2;
      (w % 2 == 0 ? one.wall_lo[axis] : one.wall_hi[axis]) = w % 2 == 0 ? a.wall_lo[axis] : a.wall_hi[axis];
      wall_contacts<Law, kClasses>(law, one, i, a.pos[i], single, nullptr, false);
      if (single.x == 0.0 && single.y == 0.0 && single.z == 0.0) continue;
      Vec3 point = a.pos[i];
      point[axis] = w % 2 == 0 ? a.wall_lo[axis] : a.wall_hi[axis];
      out.walls.push_back({static_cast<uint32_t>(i), w, point, single});
    }
    if (a.wall_block_count == 0) continue;
    BlockTouch touch[kMaxWallBlocks];
    const int m = touch_blocks(a.wall_blocks, a.wall_block_count, a.pos[i], a.rad[i], touch);
    for (int q = 0; q < m; ++q) {
      const WallContact c = wall_force_of<Law, kClasses>(law, a, i, touch[q].overlap_m);
      out.walls.push_back({static_cast<uint32_t>(i), 6 + touch[q].block, touch[q].point_m, c.force_n * touch[q].normal});
    }
  }
  return out;
}

}  // namespace

// Spheres of more than one material take the instantiation that reads their classes; one material
// keeps the loop it had before classes existed (the check per pair cost 15 % at 5000 spheres).
// The one place that names the laws: calls body(law, classes) with the Model's law object and
// classes a std::bool_constant.
namespace {
bool has_classes(const Model& model, const State& s) { return !model.extra_materials.empty() && !s.material_class.empty(); }

template <class Body>
auto with_contact_law(const Model& model, const State& s, Body&& body) {
  const bool classes = has_classes(model, s);
  switch (model.law.kind) {
    case ContactLawKind::linear: {
      const LinearContact law(model);
      return classes ? body(law, std::true_type{}) : body(law, std::false_type{});
    }
    case ContactLawKind::hertz_mindlin: {
      const HertzMindlinContact law(model);
      return classes ? body(law, std::true_type{}) : body(law, std::false_type{});
    }
  }
  throw std::logic_error("unknown contact law");
}

// The walls' rolling moments have one slot per sphere and wall, kept as spheres are added.
void size_wall_rolling(const Model& model, State& s) {
  if (model.law.rolling_at_walls() && s.wall_rolling_moment_nm.size() != 6 * s.size())
    s.wall_rolling_moment_nm.resize(6 * s.size());
}

double force_stage(const Model& model, State& s, bool with_stats, bool advance_spheres) {
  size_wall_rolling(model, s);
  return with_contact_law(model, s, [&](const auto& law, auto classes) {
    return contact_pass<std::decay_t<decltype(law)>, decltype(classes)::value>(law, model, s, with_stats, advance_spheres);
  });
}
}  // namespace

ContactList list_contacts(const Model& model, const State& s) {
  return with_contact_law(model, s, [&](const auto& law, auto classes) {
    return contacts_of<std::decay_t<decltype(law)>, decltype(classes)::value>(law, model, s);
  });
}

void compute_forces(const Model& model, State& s, bool with_stats) { force_stage(model, s, with_stats, false); }

double compute_forces_and_advance(const Model& model, State& s, bool with_stats) {
  return force_stage(model, s, with_stats, true);
}

}  // namespace demcal
