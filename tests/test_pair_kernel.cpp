// The SIMD pair kernels (engine/linear_pairs_simd.hpp) against the scalar linear law, lane by lane:
// every output and every spring must carry the same bits, for touching and separated pairs,
// sliding and sticking ones, springs of -0, and a partial group at a batch's end; each kernel the
// CPU has is tried.
#include <gtest/gtest.h>

#include <cstring>
#include <random>
#include <stdexcept>
#include <vector>

#include "contact_linear.hpp"
#include "linear_pairs_simd.hpp"

using namespace demcal;

namespace {

bool same_bits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }
bool same_bits(Vec3 a, Vec3 b) { return same_bits(a.x, b.x) && same_bits(a.y, b.y) && same_bits(a.z, b.z); }

struct Cloud {
  std::vector<Vec3> pos, vel, ang, shear;
  std::vector<double> rad;
  std::vector<uint32_t> row_start, partner;
};

// Spheres on a jittered line, each row listing the next few, so that about half the listed pairs
// touch; springs random, some large enough to be capped, some zero and some -0.
Cloud make_cloud(uint64_t seed, int n) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Cloud c;
  for (int i = 0; i < n; ++i) {
    c.rad.push_back(0.04 + 0.01 * u(rng));
    c.pos.push_back({0.05 * i + 0.01 * u(rng), 0.02 * u(rng), 0.02 * u(rng)});
    c.vel.push_back({0.1 * u(rng), 0.1 * u(rng), 0.1 * u(rng)});
    c.ang.push_back({3 * u(rng), 3 * u(rng), 3 * u(rng)});
  }
  c.row_start.push_back(0);
  for (int i = 0; i < n; ++i) {
    for (int j = i + 1; j < std::min(n, i + 4); ++j) {
      c.partner.push_back(static_cast<uint32_t>(j));
      const int kind = static_cast<int>(rng() % 4);
      c.shear.push_back(kind == 0   ? Vec3{}
                        : kind == 1 ? Vec3{-0.0, 0.0, -0.0}
                                    : Vec3{5e3 * u(rng) * kind, 5e3 * u(rng), 5e3 * u(rng)});
    }
    c.row_start.push_back(static_cast<uint32_t>(c.partner.size()));
  }
  return c;
}

// The SIMD kernels this CPU can run.
std::vector<PairKernel> simd_kernels() {
  std::vector<PairKernel> out;
  for (PairKernel k : {PairKernel::avx2, PairKernel::avx512})
    if (static_cast<int>(k) <= static_cast<int>(best_pair_kernel())) out.push_back(k);
  return out;
}

// Runs body with each SIMD kernel in use, then restores the best.
template <class Body>
void with_each_kernel(Body body) {
  for (PairKernel k : simd_kernels()) {
    SCOPED_TRACE(pair_kernel_name(k));
    set_pair_kernel(k);
    body();
  }
  set_pair_kernel(best_pair_kernel());
}

}  // namespace

TEST(PairKernel, EachLaneHasTheScalarLawsBits) {
  if (simd_kernels().empty()) GTEST_SKIP() << "no SIMD kernel on this CPU";
  with_each_kernel([] {
  ContactLaw law;
  law.young_pa = 15e6;
  law.stiffness_ratio = 0.3;
  const double tan_phi = 0.5, dt = 2e-5;
  long touching = 0, capped = 0, separated = 0, kept_negative_zero = 0;
  for (uint64_t seed = 1; seed <= 20; ++seed) {
    Cloud c = make_cloud(seed, 60);  // 171 pairs: the last group of four is partial
    const std::vector<Vec3> before = c.shear;
    const uint32_t pairs = static_cast<uint32_t>(c.partner.size());
    ASSERT_LE(pairs, kPairBatchSlots);
    ASSERT_NE(pairs % 4, 0u);
    PairBatch batch;
    for (uint32_t i = 0; i + 1 < c.row_start.size(); ++i)
      for (uint32_t k = c.row_start[i]; k < c.row_start[i + 1]; ++k) batch.row[k] = i;
    const LinearPairInputs in{c.pos.data(), c.vel.data(), c.ang.data(), c.rad.data(), c.partner.data(), c.shear.data(),
                              pairs, law.young_pa, law.stiffness_ratio, tan_phi, dt};
    linear_pairs(in, 0, pairs, batch);
    for (uint32_t k = 0; k < pairs; ++k) {
      const uint32_t i = batch.row[k], j = c.partner[k];
      const Vec3 d = c.pos[j] - c.pos[i];
      const double rr = c.rad[i] + c.rad[j];
      Vec3 spring = before[k];
      if (norm2(d) >= rr * rr) {
        ++separated;
        EXPECT_EQ(batch.touching[k], 0) << "pair " << k;
        if (spring.x != 0.0 || spring.y != 0.0 || spring.z != 0.0) spring = Vec3{};
        else kept_negative_zero += std::signbit(spring.x);
        EXPECT_TRUE(same_bits(c.shear[k], spring)) << "separated pair " << k << " seed " << seed;
        continue;
      }
      ++touching;
      const PairResult r = linear_pair_force(law, tan_phi, dt, c.rad[i], c.rad[j], d, std::sqrt(norm2(d)), c.vel[i], c.vel[j],
                                             c.ang[i], c.ang[j], spring);
      capped += std::abs(norm(spring) - r.normal_force_n * tan_phi) < 1e-9 * r.normal_force_n;
      ASSERT_EQ(batch.touching[k], 1) << "pair " << k;
      EXPECT_TRUE(same_bits(c.shear[k], spring)) << "spring of pair " << k << " seed " << seed;
      EXPECT_TRUE(same_bits({batch.force_on_i[0][k], batch.force_on_i[1][k], batch.force_on_i[2][k]}, r.force_on_i)) << k;
      EXPECT_TRUE(same_bits({batch.torque_i[0][k], batch.torque_i[1][k], batch.torque_i[2][k]}, r.torque_i)) << k;
      EXPECT_TRUE(same_bits({batch.torque_j[0][k], batch.torque_j[1][k], batch.torque_j[2][k]}, r.torque_j)) << k;
      EXPECT_TRUE(same_bits(batch.normal_force_n[k], r.normal_force_n)) << k;
    }
  }
  // The cases the test is for all occurred.
  EXPECT_GT(touching, 500);
  EXPECT_GT(separated, 500);
  EXPECT_GT(capped, 50);
  EXPECT_GT(kept_negative_zero, 20);
  });
}

// A batch that starts inside the pair list and ends at the arrays' last element.
TEST(PairKernel, ABatchMayStartAnywhereAndEndAtTheLastSphere) {
  if (simd_kernels().empty()) GTEST_SKIP() << "no SIMD kernel on this CPU";
  with_each_kernel([] {
  Cloud c = make_cloud(7, 40);
  Cloud scalar = c;
  const uint32_t pairs = static_cast<uint32_t>(c.partner.size()), k0 = 5;
  PairBatch batch;
  for (uint32_t i = 0; i + 1 < c.row_start.size(); ++i)
    for (uint32_t k = c.row_start[i]; k < c.row_start[i + 1]; ++k)
      if (k >= k0) batch.row[k - k0] = i;
  ContactLaw law;
  const LinearPairInputs in{c.pos.data(), c.vel.data(), c.ang.data(), c.rad.data(), c.partner.data(), c.shear.data(),
                            pairs, law.young_pa, law.stiffness_ratio, 0.4, 1e-5};
  linear_pairs(in, k0, pairs - k0, batch);
  for (uint32_t k = 0; k < k0; ++k) EXPECT_TRUE(same_bits(c.shear[k], scalar.shear[k])) << "slot " << k << " is outside the batch";
  for (uint32_t k = k0; k < pairs; ++k) {
    const uint32_t i = batch.row[k - k0], j = c.partner[k];
    const Vec3 d = c.pos[j] - c.pos[i];
    const double rr = c.rad[i] + c.rad[j];
    if (norm2(d) >= rr * rr) continue;
    const PairResult r = linear_pair_force(law, 0.4, 1e-5, c.rad[i], c.rad[j], d, std::sqrt(norm2(d)), c.vel[i], c.vel[j],
                                           c.ang[i], c.ang[j], scalar.shear[k]);
    EXPECT_TRUE(same_bits(c.shear[k], scalar.shear[k])) << k;
    EXPECT_TRUE(same_bits(batch.normal_force_n[k - k0], r.normal_force_n)) << k;
  }
  EXPECT_EQ(c.partner.back(), 39u);
  });
}

TEST(PairKernel, AKernelTheCpuLacksIsRefused) {
  if (best_pair_kernel() == PairKernel::avx512) GTEST_SKIP() << "this CPU has every kernel";
  EXPECT_THROW(set_pair_kernel(PairKernel::avx512), std::invalid_argument);
  EXPECT_EQ(pair_kernel(), best_pair_kernel());
}
