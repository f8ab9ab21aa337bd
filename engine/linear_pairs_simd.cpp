// AVX2 kernel of the linear law over listed pairs (linear_pairs_simd.hpp). Compiled for any x86-64:
// only the functions marked target("avx2") use the instructions, and the force stage calls them
// only after the CPU said it has them. No fused multiply-add anywhere (AVX2 does not imply FMA, and
// the build has -ffp-contract=off), so each lane rounds as the scalar code does.
#include "linear_pairs_simd.hpp"

#include <atomic>

#if defined(__x86_64__)
#include <immintrin.h>
#endif

namespace demcal {

namespace {
bool cpu_has_avx2() {
#if defined(__x86_64__)
  return __builtin_cpu_supports("avx2");
#else
  return false;
#endif
}
std::atomic<bool> kernel_on{cpu_has_avx2()};
}  // namespace

bool simd_pair_kernel_enabled() { return kernel_on.load(std::memory_order_relaxed); }
void set_simd_pair_kernel(bool on) { kernel_on.store(on && cpu_has_avx2(), std::memory_order_relaxed); }

#if defined(__x86_64__)
namespace {

#define DEMCAL_AVX2 __attribute__((target("avx2"), always_inline)) inline

struct V3 {
  __m256d x, y, z;
};

DEMCAL_AVX2 __m256d add(__m256d a, __m256d b) { return _mm256_add_pd(a, b); }
DEMCAL_AVX2 __m256d sub(__m256d a, __m256d b) { return _mm256_sub_pd(a, b); }
DEMCAL_AVX2 __m256d mul(__m256d a, __m256d b) { return _mm256_mul_pd(a, b); }
DEMCAL_AVX2 V3 add(V3 a, V3 b) { return {add(a.x, b.x), add(a.y, b.y), add(a.z, b.z)}; }
DEMCAL_AVX2 V3 sub(V3 a, V3 b) { return {sub(a.x, b.x), sub(a.y, b.y), sub(a.z, b.z)}; }
DEMCAL_AVX2 V3 scale(__m256d s, V3 a) { return {mul(s, a.x), mul(s, a.y), mul(s, a.z)}; }
// (a.x b.x + a.y b.y) + a.z b.z, as vec3.hpp's dot.
DEMCAL_AVX2 __m256d dot(V3 a, V3 b) { return add(add(mul(a.x, b.x), mul(a.y, b.y)), mul(a.z, b.z)); }
DEMCAL_AVX2 V3 cross(V3 a, V3 b) {
  return {sub(mul(a.y, b.z), mul(a.z, b.y)), sub(mul(a.z, b.x), mul(a.x, b.z)), sub(mul(a.x, b.y), mul(a.y, b.x))};
}

// Four Vec3 at indices idx[0..3] as x, y and z across the lanes (a masked load reads no byte past
// the third double, so the last element of an array is safe).
DEMCAL_AVX2 V3 load(const Vec3* base, const uint32_t idx[4]) {
  const __m256i xyz = _mm256_setr_epi64x(-1, -1, -1, 0);
  const __m256d r0 = _mm256_maskload_pd(&base[idx[0]].x, xyz), r1 = _mm256_maskload_pd(&base[idx[1]].x, xyz);
  const __m256d r2 = _mm256_maskload_pd(&base[idx[2]].x, xyz), r3 = _mm256_maskload_pd(&base[idx[3]].x, xyz);
  const __m256d t0 = _mm256_unpacklo_pd(r0, r1), t1 = _mm256_unpackhi_pd(r0, r1);
  const __m256d t2 = _mm256_unpacklo_pd(r2, r3), t3 = _mm256_unpackhi_pd(r2, r3);
  return {_mm256_permute2f128_pd(t0, t2, 0x20), _mm256_permute2f128_pd(t1, t3, 0x20), _mm256_permute2f128_pd(t0, t2, 0x31)};
}

// The inverse of load, for the lanes below `lanes` only.
DEMCAL_AVX2 void store(Vec3* base, const uint32_t idx[4], V3 v, uint32_t lanes) {
  const __m256i xyz = _mm256_setr_epi64x(-1, -1, -1, 0);
  const __m256d t0 = _mm256_unpacklo_pd(v.x, v.y), t1 = _mm256_unpackhi_pd(v.x, v.y);
  const __m256d t2 = _mm256_unpacklo_pd(v.z, v.z), t3 = _mm256_unpackhi_pd(v.z, v.z);
  const __m256d r[4] = {_mm256_permute2f128_pd(t0, t2, 0x20), _mm256_permute2f128_pd(t1, t3, 0x20),
                        _mm256_permute2f128_pd(t0, t2, 0x31), _mm256_permute2f128_pd(t1, t3, 0x31)};
  for (uint32_t l = 0; l < lanes; ++l) _mm256_maskstore_pd(&base[idx[l]].x, xyz, r[l]);
}

DEMCAL_AVX2 __m256d gather(const double* base, const uint32_t idx[4]) {
  return _mm256_setr_pd(base[idx[0]], base[idx[1]], base[idx[2]], base[idx[3]]);
}

DEMCAL_AVX2 void put(double* out, __m256d v) { _mm256_store_pd(out, v); }

// One group of four slots, lanes of them real (the rest repeat the last real slot and store no
// spring). Lane by lane this is pair_contact's linear path: linear_pair_force, update_shear_force,
// pair_result.
__attribute__((target("avx2"))) void group(const LinearPairInputs& in, const uint32_t k[4], const uint32_t i[4],
                                           uint32_t lanes, PairBatch& out, uint32_t at) {
  uint32_t j[4];
  for (int l = 0; l < 4; ++l) j[l] = in.partner[k[l]];
  const V3 pi = load(in.pos, i), pj = load(in.pos, j);
  const __m256d ri = gather(in.rad, i), rj = gather(in.rad, j);
  const V3 d = sub(pj, pi);
  const __m256d rr = add(ri, rj);
  const __m256d dist2 = dot(d, d);
  // Touching unless dist2 >= rr^2, as the scalar test (a NaN distance counts as touching there too).
  const __m256d touch = _mm256_cmp_pd(dist2, mul(rr, rr), _CMP_NGE_UQ);
  const V3 old_shear = load(in.shear, k);

  const __m256d dist = _mm256_sqrt_pd(dist2);
  const __m256d kn = _mm256_div_pd(mul(mul(mul(_mm256_set1_pd(2.0), _mm256_set1_pd(in.young_pa)), ri), rj), add(ri, rj));
  const __m256d ks = mul(_mm256_set1_pd(in.stiffness_ratio), kn);
  const V3 n = scale(_mm256_div_pd(_mm256_set1_pd(1.0), dist), d);
  const __m256d overlap = sub(add(ri, rj), dist);
  const __m256d fn = mul(kn, overlap);

  // update_shear_force: onto the contact plane, the twist, the increment, the Coulomb cap.
  const V3 wi = load(in.ang, i), wj = load(in.ang, j);
  const __m256d dt = _mm256_set1_pd(in.dt);
  V3 s = sub(old_shear, scale(dot(old_shear, n), n));
  const V3 twist = scale(mul(mul(_mm256_set1_pd(0.5), dt), dot(n, add(wi, wj))), n);
  s = sub(s, cross(s, twist));
  const __m256d sign = _mm256_set1_pd(-0.0);
  const V3 vi = load(in.vel, i), vj = load(in.vel, j);
  const V3 vrel = sub(add(vj, cross(wj, scale(_mm256_xor_pd(rj, sign), n))), add(vi, cross(wi, scale(ri, n))));
  const V3 vt = sub(vrel, scale(dot(vrel, n), n));
  s = sub(s, scale(mul(ks, dt), vt));
  const __m256d max_fs = mul(fn, _mm256_set1_pd(in.tan_phi));
  const __m256d fs2 = dot(s, s);
  const __m256d capped = _mm256_cmp_pd(fs2, mul(max_fs, max_fs), _CMP_GT_OQ);
  const V3 s_cap = scale(_mm256_div_pd(max_fs, _mm256_sqrt_pd(fs2)), s);
  s = {_mm256_blendv_pd(s.x, s_cap.x, capped), _mm256_blendv_pd(s.y, s_cap.y, capped), _mm256_blendv_pd(s.z, s_cap.z, capped)};

  // A pair that does not touch loses its spring, written only if it had one (so a -0 stays -0).
  const __m256d zero = _mm256_setzero_pd();
  const __m256d had_none = _mm256_and_pd(_mm256_and_pd(_mm256_cmp_pd(old_shear.x, zero, _CMP_EQ_OQ), _mm256_cmp_pd(old_shear.y, zero, _CMP_EQ_OQ)),
                                         _mm256_cmp_pd(old_shear.z, zero, _CMP_EQ_OQ));
  const V3 kept = {_mm256_and_pd(old_shear.x, had_none), _mm256_and_pd(old_shear.y, had_none), _mm256_and_pd(old_shear.z, had_none)};
  const V3 new_shear = {_mm256_blendv_pd(kept.x, s.x, touch), _mm256_blendv_pd(kept.y, s.y, touch), _mm256_blendv_pd(kept.z, s.z, touch)};
  store(in.shear, k, new_shear, lanes);

  // pair_result: the force on i, and the torques with lever arms R - overlap/2.
  const V3 f = sub(scale(_mm256_xor_pd(fn, sign), n), s);
  const V3 nf = cross(n, f);
  const __m256d half_overlap = mul(_mm256_set1_pd(0.5), overlap);
  const V3 ti = scale(sub(ri, half_overlap), nf), tj = scale(sub(rj, half_overlap), nf);
  put(&out.force_on_i[0][at], f.x), put(&out.force_on_i[1][at], f.y), put(&out.force_on_i[2][at], f.z);
  put(&out.torque_i[0][at], ti.x), put(&out.torque_i[1][at], ti.y), put(&out.torque_i[2][at], ti.z);
  put(&out.torque_j[0][at], tj.x), put(&out.torque_j[1][at], tj.y), put(&out.torque_j[2][at], tj.z);
  put(&out.normal_force_n[at], fn);
  const int touching = _mm256_movemask_pd(touch);
  for (int l = 0; l < 4; ++l) out.touching[at + l] = static_cast<uint8_t>((touching >> l) & 1);
}

}  // namespace

// Groups start at multiples of four from `at` = 0, so the outputs' stores are aligned.
__attribute__((target("avx2"))) void linear_pairs_avx2(const LinearPairInputs& in, uint32_t k0, uint32_t count, PairBatch& out) {
  constexpr uint32_t kPrefetchPairs = 32;  // as the scalar loop (forces.cpp)
  for (uint32_t at = 0; at < count; at += 4) {
    const uint32_t lanes = count - at < 4 ? count - at : 4;
    uint32_t k[4], i[4];
    for (uint32_t l = 0; l < 4; ++l) {
      const uint32_t real = l < lanes ? l : lanes - 1;
      k[l] = k0 + at + real;
      i[l] = out.row[at + real];
    }
    if (k0 + at + kPrefetchPairs + 3 < in.pairs) {
      for (uint32_t l = 0; l < 4; ++l) {
        const uint32_t ahead = in.partner[k0 + at + kPrefetchPairs + l];
        __builtin_prefetch(&in.pos[ahead]);
        __builtin_prefetch(&in.rad[ahead]);
        __builtin_prefetch(&in.vel[ahead]);
        __builtin_prefetch(&in.ang[ahead]);
      }
    }
    group(in, k, i, lanes, out, at);
  }
}

#else
void linear_pairs_avx2(const LinearPairInputs&, uint32_t, uint32_t, PairBatch&) {}
#endif

}  // namespace demcal
