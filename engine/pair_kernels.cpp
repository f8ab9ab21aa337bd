// SIMD kernels of the contact laws over listed pairs (pair_kernels.hpp). Compiled for any
// x86-64: only the functions marked with a target attribute use its instructions, and the force stage reaches
// it only after the CPU said it has them. The group arithmetic is written once
// (pair_kernel_lanes.inc) on lane operations defined per instruction set below. No fused
// multiply-add anywhere (the build has -ffp-contract=off and no intrinsic here fuses), so each lane
// rounds as the scalar code does.
#include "pair_kernels.hpp"

#include <atomic>
#include <cstdlib>
#include <stdexcept>
#include <string>

#include "sphere_advance.hpp"

#if defined(__x86_64__)
#include <immintrin.h>
#endif

namespace demcal {

namespace {
PairKernel detect_best() {
#if defined(__x86_64__)
  if (__builtin_cpu_supports("avx512f")) return PairKernel::avx512;
  if (__builtin_cpu_supports("avx2")) return PairKernel::avx2;
#endif
  return PairKernel::scalar;
}
const PairKernel kBest = detect_best();
std::atomic<PairKernel> active{kBest};
}  // namespace

const char* pair_kernel_name(PairKernel k) {
  switch (k) {
    case PairKernel::scalar: return "scalar";
    case PairKernel::avx2: return "avx2";
    case PairKernel::avx512: return "avx512";
  }
  return "?";
}

std::optional<PairKernel> pair_kernel_named(std::string_view name) {
  for (PairKernel k : {PairKernel::scalar, PairKernel::avx2, PairKernel::avx512})
    if (name == pair_kernel_name(k)) return k;
  return std::nullopt;
}

PairKernel best_pair_kernel() { return kBest; }
PairKernel pair_kernel() { return active.load(std::memory_order_relaxed); }

void set_pair_kernel(PairKernel k) {
  if (static_cast<int>(k) > static_cast<int>(kBest))
    throw std::invalid_argument(std::string("pair kernel ") + pair_kernel_name(k) + " needs instructions this CPU lacks (best: " +
                                pair_kernel_name(kBest) + ")");
  active.store(k, std::memory_order_relaxed);
}

void set_pair_kernel_from_environment() {
  const char* value = std::getenv("DEMCAL_PAIR_KERNEL");
  if (!value) return;
  const std::optional<PairKernel> k = pair_kernel_named(value);
  if (!k) throw std::invalid_argument(std::string("DEMCAL_PAIR_KERNEL=") + value + ": expected scalar, avx2 or avx512");
  try {
    set_pair_kernel(*k);
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(std::string("DEMCAL_PAIR_KERNEL=") + value + ": " + e.what());
  }
}

#if defined(__x86_64__)

// Every function of a section carries its instruction set's target attribute (DEMCAL_TARGET, and
// DEMCAL_LANES for the inlined lane operations), which GCC and clang both honour.

// ---- AVX2: four lanes, masks as all-ones lanes.
#define DEMCAL_TARGET __attribute__((target("avx2")))
#define DEMCAL_LANES inline __attribute__((always_inline, target("avx2")))
namespace avx2_lanes {
constexpr uint32_t kLanes = 4;
using D = __m256d;
using M = __m256d;
DEMCAL_LANES D add(D a, D b) { return _mm256_add_pd(a, b); }
DEMCAL_LANES D sub(D a, D b) { return _mm256_sub_pd(a, b); }
DEMCAL_LANES D mul(D a, D b) { return _mm256_mul_pd(a, b); }
DEMCAL_LANES D div(D a, D b) { return _mm256_div_pd(a, b); }
DEMCAL_LANES D sqrt(D a) { return _mm256_sqrt_pd(a); }
DEMCAL_LANES D set1(double x) { return _mm256_set1_pd(x); }
DEMCAL_LANES D min(D a, D b) { return _mm256_min_pd(a, b); }  // a < b ? a : b, as std::min(b, a)
DEMCAL_LANES D negate(D a) { return _mm256_xor_pd(a, _mm256_set1_pd(-0.0)); }  // the sign bit, as scalar -x
DEMCAL_LANES M not_greater_equal(D a, D b) { return _mm256_cmp_pd(a, b, _CMP_NGE_UQ); }
DEMCAL_LANES M greater(D a, D b) { return _mm256_cmp_pd(a, b, _CMP_GT_OQ); }
DEMCAL_LANES M equal(D a, D b) { return _mm256_cmp_pd(a, b, _CMP_EQ_OQ); }
DEMCAL_LANES M both(M a, M b) { return _mm256_and_pd(a, b); }
DEMCAL_LANES D select(M m, D if_false, D if_true) { return _mm256_blendv_pd(if_false, if_true, m); }
DEMCAL_LANES D keep(M m, D a) { return _mm256_and_pd(a, m); }  // a where m, else +0
DEMCAL_LANES uint32_t lane_bits(M m) { return static_cast<uint32_t>(_mm256_movemask_pd(m)); }
DEMCAL_LANES void put(double* out, D v) { _mm256_store_pd(out, v); }
DEMCAL_LANES D load_d(const double* base, const uint32_t* idx) {
  return _mm256_setr_pd(base[idx[0]], base[idx[1]], base[idx[2]], base[idx[3]]);
}
// Four Vec3 at idx[] as x, y and z across the lanes; a masked load reads no byte past the third
// double, so the last element of an array is safe.
DEMCAL_LANES void load_rows(const Vec3* base, const uint32_t* idx, D& x, D& y, D& z) {
  const __m256i xyz = _mm256_setr_epi64x(-1, -1, -1, 0);
  const D r0 = _mm256_maskload_pd(&base[idx[0]].x, xyz), r1 = _mm256_maskload_pd(&base[idx[1]].x, xyz);
  const D r2 = _mm256_maskload_pd(&base[idx[2]].x, xyz), r3 = _mm256_maskload_pd(&base[idx[3]].x, xyz);
  const D t0 = _mm256_unpacklo_pd(r0, r1), t1 = _mm256_unpackhi_pd(r0, r1);
  const D t2 = _mm256_unpacklo_pd(r2, r3), t3 = _mm256_unpackhi_pd(r2, r3);
  x = _mm256_permute2f128_pd(t0, t2, 0x20), y = _mm256_permute2f128_pd(t1, t3, 0x20), z = _mm256_permute2f128_pd(t0, t2, 0x31);
}
// The inverse, for the lanes below `lanes` only.
DEMCAL_LANES void store_rows(Vec3* base, const uint32_t* idx, D x, D y, D z, uint32_t lanes) {
  const __m256i xyz = _mm256_setr_epi64x(-1, -1, -1, 0);
  const D t0 = _mm256_unpacklo_pd(x, y), t1 = _mm256_unpackhi_pd(x, y);
  const D t2 = _mm256_unpacklo_pd(z, z), t3 = _mm256_unpackhi_pd(z, z);
  const D r[4] = {_mm256_permute2f128_pd(t0, t2, 0x20), _mm256_permute2f128_pd(t1, t3, 0x20),
                  _mm256_permute2f128_pd(t0, t2, 0x31), _mm256_permute2f128_pd(t1, t3, 0x31)};
  for (uint32_t l = 0; l < lanes; ++l) _mm256_maskstore_pd(&base[idx[l]].x, xyz, r[l]);
}
#define DEMCAL_LOAD_V3 V3 v; load_rows(base, idx, v.x, v.y, v.z); return v;
#define DEMCAL_STORE_V3 store_rows(base, idx, v.x, v.y, v.z, lanes);
#include "pair_kernel_lanes.inc"

// SphereAdvance::operator() with x, y and z in three lanes.
DEMCAL_LANES D load3(const Vec3& v) { return _mm256_set_m128d(_mm_load_sd(&v.z), _mm_loadu_pd(&v.x)); }
DEMCAL_LANES void store3(Vec3& v, D x) {
  _mm_storeu_pd(&v.x, _mm256_castpd256_pd128(x));
  _mm_store_sd(&v.z, _mm256_extractf128_pd(x, 1));
}
// damp() of sphere_advance.hpp: acc *= 1 - lambda sign(acc (vel + half_dt acc)), the sign +1, -1
// or 0 (0 for NaN) as (x > 0) - (x < 0) gives it.
DEMCAL_LANES D damp(D acc, D vel, D lambda, D half_dt) {
  const D x = mul(acc, add(vel, mul(half_dt, acc)));
  const D one = set1(1.0), zero = set1(0.0);
  const D sign = sub(_mm256_and_pd(greater(x, zero), one), _mm256_and_pd(_mm256_cmp_pd(x, zero, _CMP_LT_OQ), one));
  return mul(acc, sub(one, mul(lambda, sign)));
}
DEMCAL_TARGET double advance(const SphereAdvance& s, size_t i) {
  const D dt = set1(s.dt), half_dt = set1(s.half_dt), lambda = set1(s.lambda);
  D a = mul(set1(s.inv_mass[i]), load3(s.force[i]));
  if (s.gravity && s.inv_mass[i] != 0.0) a = add(a, _mm256_setr_pd(s.g.x, s.g.y, s.g.z, 0.0));
  D vel = load3(s.vel[i]);
  a = damp(a, vel, lambda, half_dt);
  vel = add(vel, mul(dt, a));
  store3(s.vel[i], vel);
  const D pos = add(load3(s.pos[i]), mul(dt, vel));
  store3(s.pos[i], pos);
  const D ang = load3(s.ang[i]);
  const D alpha = damp(mul(set1(s.inv_inertia[i]), load3(s.torque[i])), ang, lambda, half_dt);
  store3(s.ang[i], add(ang, mul(dt, alpha)));
  alignas(32) double d2[4];
  const D d = sub(pos, load3(s.at_build[i]));
  _mm256_store_pd(d2, mul(d, d));
  return (d2[0] + d2[1]) + d2[2];
}
}  // namespace avx2_lanes
#undef DEMCAL_TARGET
#undef DEMCAL_LANES

// ---- AVX-512: eight lanes, masks as bits.
#define DEMCAL_TARGET __attribute__((target("avx512f")))
#define DEMCAL_LANES inline __attribute__((always_inline, target("avx512f")))
namespace avx512_lanes {
constexpr uint32_t kLanes = 8;
using D = __m512d;
using M = __mmask8;
DEMCAL_LANES D add(D a, D b) { return _mm512_add_pd(a, b); }
DEMCAL_LANES D sub(D a, D b) { return _mm512_sub_pd(a, b); }
DEMCAL_LANES D mul(D a, D b) { return _mm512_mul_pd(a, b); }
DEMCAL_LANES D div(D a, D b) { return _mm512_div_pd(a, b); }
DEMCAL_LANES D sqrt(D a) { return _mm512_sqrt_pd(a); }
DEMCAL_LANES D set1(double x) { return _mm512_set1_pd(x); }
DEMCAL_LANES D min(D a, D b) { return _mm512_min_pd(a, b); }  // a < b ? a : b, as std::min(b, a)
DEMCAL_LANES D negate(D a) {  // the sign bit, as scalar -x
  return _mm512_castsi512_pd(_mm512_xor_si512(_mm512_castpd_si512(a), _mm512_set1_epi64(static_cast<long long>(0x8000000000000000ull))));
}
DEMCAL_LANES M not_greater_equal(D a, D b) { return _mm512_cmp_pd_mask(a, b, _CMP_NGE_UQ); }
DEMCAL_LANES M greater(D a, D b) { return _mm512_cmp_pd_mask(a, b, _CMP_GT_OQ); }
DEMCAL_LANES M equal(D a, D b) { return _mm512_cmp_pd_mask(a, b, _CMP_EQ_OQ); }
DEMCAL_LANES M both(M a, M b) { return static_cast<M>(a & b); }
DEMCAL_LANES D select(M m, D if_false, D if_true) { return _mm512_mask_blend_pd(m, if_false, if_true); }
DEMCAL_LANES D keep(M m, D a) { return _mm512_maskz_mov_pd(m, a); }
DEMCAL_LANES uint32_t lane_bits(M m) { return m; }
DEMCAL_LANES void put(double* out, D v) { _mm512_store_pd(out, v); }
DEMCAL_LANES D load_d(const double* base, const uint32_t* idx) {
  return _mm512_setr_pd(base[idx[0]], base[idx[1]], base[idx[2]], base[idx[3]], base[idx[4]], base[idx[5]], base[idx[6]], base[idx[7]]);
}
// Eight Vec3 at idx[] as x, y and z across the lanes: eight masked loads of x, y, z (no byte past
// the third double), paired into four registers, then transposed.
DEMCAL_LANES void load_rows(const Vec3* base, const uint32_t* idx, D& x, D& y, D& z) {
  const __m256i xyz = _mm256_setr_epi64x(-1, -1, -1, 0);
  D r[4];
  for (int q = 0; q < 4; ++q)
    r[q] = _mm512_insertf64x4(_mm512_castpd256_pd512(_mm256_maskload_pd(&base[idx[q]].x, xyz)), _mm256_maskload_pd(&base[idx[q + 4]].x, xyz), 1);
  // r[q] = rows q and q + 4. Within each 128-bit lane: t0 (x, x | z, z) of rows 0, 1; t1 (y, y | w, w).
  const D t0 = _mm512_unpacklo_pd(r[0], r[1]), t1 = _mm512_unpackhi_pd(r[0], r[1]);
  const D t2 = _mm512_unpacklo_pd(r[2], r[3]), t3 = _mm512_unpackhi_pd(r[2], r[3]);
  const __m512i first = _mm512_setr_epi64(0, 1, 8, 9, 4, 5, 12, 13), second = _mm512_setr_epi64(2, 3, 10, 11, 6, 7, 14, 15);
  x = _mm512_permutex2var_pd(t0, first, t2);
  y = _mm512_permutex2var_pd(t1, first, t3);
  z = _mm512_permutex2var_pd(t0, second, t2);
}
// The inverse, for the lanes below `lanes` only.
DEMCAL_LANES void store_rows(Vec3* base, const uint32_t* idx, D x, D y, D z, uint32_t lanes) {
  const __m256i xyz = _mm256_setr_epi64x(-1, -1, -1, 0);
  const D a = _mm512_unpacklo_pd(x, y), b = _mm512_unpackhi_pd(x, y);  // rows 0, 2, 4, 6 and 1, 3, 5, 7: (x, y)
  const D c = _mm512_unpacklo_pd(z, z), d = _mm512_unpackhi_pd(z, z);  // the same rows: (z, z)
  const __m512i low = _mm512_setr_epi64(0, 1, 8, 9, 2, 3, 10, 11), high = _mm512_setr_epi64(4, 5, 12, 13, 6, 7, 14, 15);
  const D rows[4] = {_mm512_permutex2var_pd(a, low, c), _mm512_permutex2var_pd(b, low, d),    // rows 0, 2 and 1, 3
                     _mm512_permutex2var_pd(a, high, c), _mm512_permutex2var_pd(b, high, d)};  // rows 4, 6 and 5, 7
  for (uint32_t l = 0; l < lanes; ++l) {
    const D& pair = rows[(l / 4) * 2 + (l % 2)];
    const __m256d row = (l / 2) % 2 == 0 ? _mm512_castpd512_pd256(pair) : _mm512_extractf64x4_pd(pair, 1);
    _mm256_maskstore_pd(&base[idx[l]].x, xyz, row);
  }
}
#define DEMCAL_LOAD_V3 V3 v; load_rows(base, idx, v.x, v.y, v.z); return v;
#define DEMCAL_STORE_V3 store_rows(base, idx, v.x, v.y, v.z, lanes);
#include "pair_kernel_lanes.inc"
}  // namespace avx512_lanes
#undef DEMCAL_TARGET
#undef DEMCAL_LANES

void law_pairs(const PairInputs& in, uint32_t k0, uint32_t count, PairBatch& out) {
  if (pair_kernel() == PairKernel::avx512) avx512_lanes::pairs(in, k0, count, out);
  else avx2_lanes::pairs(in, k0, count, out);
}
double advance_sphere_simd(const SphereAdvance& advance, size_t i) { return avx2_lanes::advance(advance, i); }

#else
void law_pairs(const PairInputs&, uint32_t, uint32_t, PairBatch&) { throw std::logic_error("no SIMD pair kernel on this CPU"); }
double advance_sphere_simd(const SphereAdvance&, size_t) { throw std::logic_error("no SIMD pair kernel on this CPU"); }
#endif

}  // namespace demcal
