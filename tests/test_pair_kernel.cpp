// The SIMD pair kernels (engine/pair_kernels.hpp) against the scalar linear law, lane by lane:
// every output and every spring must carry the same bits, for touching and separated pairs,
// sliding and sticking ones, springs of -0, and a partial group at a batch's end; each kernel the
// CPU has is tried.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "contact_hertz_mindlin.hpp"
#include "contact_linear.hpp"
#include "contact_rolling.hpp"
#include "model.hpp"
#include "pair_kernels.hpp"

using namespace demcal;

namespace {

bool same_bits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }
bool same_bits(Vec3 a, Vec3 b) { return same_bits(a.x, b.x) && same_bits(a.y, b.y) && same_bits(a.z, b.z); }

struct Cloud {
  std::vector<Vec3> pos, vel, ang, shear, rolling;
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
      c.rolling.push_back(kind == 0 ? Vec3{} : Vec3{50 * u(rng) * kind, 50 * u(rng), 50 * u(rng)});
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

// A law, with or without rolling resistance, as the force stage would run it.
struct LawCase {
  const char* name;
  ContactLaw law;
  double eta = 0;  // the rolling limit (State::rolling_friction)
};

std::vector<LawCase> law_cases() {
  ContactLaw linear;
  linear.young_pa = 15e6;
  linear.stiffness_ratio = 0.3;
  ContactLaw hertz;
  hertz.kind = ContactLawKind::hertz_mindlin;
  hertz.young_pa = 1e8;
  hertz.poisson_ratio = 0.2;
  ContactLaw linear_rolling = linear;
  linear_rolling.rolling_stiffness = 0.5;
  ContactLaw hertz_rolling = hertz;
  hertz_rolling.rolling_stiffness = 0.4;
  ContactLaw hertz_yade_rolling = hertz;
  hertz_yade_rolling.rolling_convention = RollingConvention::yade_mindlin;
  hertz_yade_rolling.rolling_stiffness_nm_per_rad = 30;
  return {{"linear", linear},
          {"hertz_mindlin", hertz},
          {"linear, relative rolling", linear_rolling, 0.3},
          {"hertz_mindlin, relative rolling", hertz_rolling, 0.05},
          {"hertz_mindlin, yade_mindlin rolling", hertz_yade_rolling, 0.2}};
}

Model model_of(const LawCase& c) {
  Model m;
  m.law = c.law;
  return m;
}

PairInputs inputs(const LawCase& c, Cloud& cloud, double tan_phi, double dt) {
  PairInputs in{};
  const bool hertz = c.law.kind == ContactLawKind::hertz_mindlin;
  in.hertz_mindlin = hertz;
  in.pos = cloud.pos.data(), in.vel = cloud.vel.data(), in.ang = cloud.ang.data(), in.rad = cloud.rad.data();
  in.partner = cloud.partner.data(), in.shear = cloud.shear.data(), in.pairs = static_cast<uint32_t>(cloud.partner.size());
  in.tan_phi = tan_phi, in.dt = dt;
  in.young_pa = c.law.young_pa, in.stiffness_ratio = c.law.stiffness_ratio;
  const HertzMindlinModuli m = hertz_mindlin_moduli(c.law);
  in.effective_young_pa = m.effective_young_pa, in.effective_shear_pa = m.effective_shear_pa;
  if (c.law.rolling()) {
    in.rolling = cloud.rolling.data();
    in.rolling_constant = c.law.rolling_convention == RollingConvention::yade_mindlin;
    in.rolling_kr = c.law.rolling_stiffness_nm_per_rad;
    in.rolling_factor = hertz ? c.law.rolling_stiffness : c.law.rolling_stiffness * c.law.stiffness_ratio;
    in.rolling_eta = c.eta;
  }
  return in;
}

// pair_contact's single-material path for a touching pair, the moment included.
PairResult scalar_pair(const LawCase& c, double tan_phi, double dt, const Cloud& cloud, uint32_t i, uint32_t j, Vec3& spring,
                       Vec3& moment) {
  const Model model = model_of(c);
  const Vec3 d = cloud.pos[j] - cloud.pos[i];
  const double dist = std::sqrt(norm2(d)), ri = cloud.rad[i], rj = cloud.rad[j];
  const auto pair_of = [&](const auto& law) {
    const PairResult r = law.pair(tan_phi, dt, ri, rj, d, dist, cloud.vel[i], cloud.vel[j], cloud.ang[i], cloud.ang[j], spring);
    if (c.law.rolling()) {
      const bool constant = c.law.rolling_convention == RollingConvention::yade_mindlin;
      const double kr = constant ? c.law.rolling_stiffness_nm_per_rad : law.relative_rolling_stiffness(ri, rj, dist);
      update_rolling_moment(kr, c.eta * r.normal_force_n * rolling_limit_lever_m(c.law, ri, rj), dt, (1.0 / dist) * d, cloud.ang[i],
                            cloud.ang[j], moment);
    }
    return r;
  };
  if (c.law.kind == ContactLawKind::hertz_mindlin) return pair_of(HertzMindlinContact(model));
  return pair_of(LinearContact(model));
}

// Runs body(law) for each law with each SIMD kernel in use, then restores the best kernel.
template <class Body>
void with_each_kernel_and_law(Body body) {
  for (PairKernel k : simd_kernels()) {
    set_pair_kernel(k);
    for (const LawCase& c : law_cases()) {
      SCOPED_TRACE(std::string(pair_kernel_name(k)) + ", " + c.name);
      body(c);
    }
  }
  set_pair_kernel(best_pair_kernel());
}

}  // namespace

TEST(PairKernel, EachLaneHasTheScalarLawsBits) {
  if (simd_kernels().empty()) GTEST_SKIP() << "no SIMD kernel on this CPU";
  with_each_kernel_and_law([](const LawCase& law) {
    const double tan_phi = 0.5, dt = 2e-5;
    long touching = 0, capped = 0, separated = 0, kept_negative_zero = 0, rolling_limited = 0;
    for (uint64_t seed = 1; seed <= 20; ++seed) {
      Cloud c = make_cloud(seed, 60);  // 171 pairs: the last group of four (or eight) is partial
      const std::vector<Vec3> before = c.shear, moments_before = c.rolling;
      const uint32_t pairs = static_cast<uint32_t>(c.partner.size());
      ASSERT_LE(pairs, kPairBatchSlots);
      ASSERT_NE(pairs % 4, 0u);
      PairBatch batch;
      for (uint32_t i = 0; i + 1 < c.row_start.size(); ++i)
        for (uint32_t k = c.row_start[i]; k < c.row_start[i + 1]; ++k) batch.row[k] = i;
      law_pairs(inputs(law, c, tan_phi, dt), 0, pairs, batch);
      for (uint32_t k = 0; k < pairs; ++k) {
        const uint32_t i = batch.row[k], j = c.partner[k];
        const Vec3 d = c.pos[j] - c.pos[i];
        const double rr = c.rad[i] + c.rad[j];
        Vec3 spring = before[k], moment = moments_before[k];
        if (norm2(d) >= rr * rr) {
          ++separated;
          if (law.law.rolling()) {
            EXPECT_TRUE(same_bits(c.rolling[k], Vec3{})) << "separated pair " << k << " keeps a moment";
          }
          EXPECT_EQ(batch.touching[k], 0) << "pair " << k;
          if (spring.x != 0.0 || spring.y != 0.0 || spring.z != 0.0) spring = Vec3{};
          else kept_negative_zero += std::signbit(spring.x);
          EXPECT_TRUE(same_bits(c.shear[k], spring)) << "separated pair " << k << " seed " << seed;
          continue;
        }
        ++touching;
        const PairResult r = scalar_pair(law, tan_phi, dt, c, i, j, spring, moment);
        if (law.law.rolling()) {
          EXPECT_TRUE(same_bits(c.rolling[k], moment)) << "moment of pair " << k << " seed " << seed;
          rolling_limited += norm2(moment) > 0 && norm2(moment) < 0.99 * norm2(moments_before[k]);
        } else {
          EXPECT_TRUE(same_bits(c.rolling[k], moments_before[k])) << "a law without rolling changed pair " << k << "'s moment";
        }
        capped += std::abs(norm(spring) - r.normal_force_n * tan_phi) < 1e-9 * r.normal_force_n;
        ASSERT_EQ(batch.touching[k], 1) << "pair " << k;
        EXPECT_TRUE(same_bits(c.shear[k], spring)) << "spring of pair " << k << " seed " << seed;
        EXPECT_TRUE(same_bits({batch.force_on_i[0][k], batch.force_on_i[1][k], batch.force_on_i[2][k]}, r.force_on_i)) << k;
        EXPECT_TRUE(same_bits({batch.torque_i[0][k], batch.torque_i[1][k], batch.torque_i[2][k]}, r.torque_i)) << k;
        EXPECT_TRUE(same_bits({batch.torque_j[0][k], batch.torque_j[1][k], batch.torque_j[2][k]}, r.torque_j)) << k;
        EXPECT_TRUE(same_bits(batch.normal_force_n[k], r.normal_force_n)) << k;
      }
    }
    // The cases the test is for all occurred: sticking and sliding contacts, separated pairs, -0 springs.
    EXPECT_GT(touching, 500);
    EXPECT_GT(touching - capped, 50);
    EXPECT_GT(separated, 500);
    EXPECT_GT(capped, 50);
    EXPECT_GT(kept_negative_zero, 20);
    if (law.law.rolling()) {
      EXPECT_GT(rolling_limited, 20);
    }
  });
}

// A batch that starts inside the pair list and ends at the arrays' last element.
TEST(PairKernel, ABatchMayStartAnywhereAndEndAtTheLastSphere) {
  if (simd_kernels().empty()) GTEST_SKIP() << "no SIMD kernel on this CPU";
  with_each_kernel_and_law([](const LawCase& law) {
    Cloud c = make_cloud(7, 40);
    Cloud scalar = c;
    const uint32_t pairs = static_cast<uint32_t>(c.partner.size()), k0 = 5;
    PairBatch batch;
    for (uint32_t i = 0; i + 1 < c.row_start.size(); ++i)
      for (uint32_t k = c.row_start[i]; k < c.row_start[i + 1]; ++k)
        if (k >= k0) batch.row[k - k0] = i;
    law_pairs(inputs(law, c, 0.4, 1e-5), k0, pairs - k0, batch);
    for (uint32_t k = 0; k < k0; ++k) EXPECT_TRUE(same_bits(c.shear[k], scalar.shear[k])) << "slot " << k << " is outside the batch";
    for (uint32_t k = k0; k < pairs; ++k) {
      const uint32_t i = batch.row[k - k0], j = c.partner[k];
      const Vec3 d = c.pos[j] - c.pos[i];
      const double rr = c.rad[i] + c.rad[j];
      if (norm2(d) >= rr * rr) continue;
      const PairResult r = scalar_pair(law, 0.4, 1e-5, scalar, i, j, scalar.shear[k], scalar.rolling[k]);
      EXPECT_TRUE(same_bits(c.shear[k], scalar.shear[k])) << k;
      EXPECT_TRUE(same_bits(c.rolling[k], scalar.rolling[k])) << k;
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
