#pragma once
// A contact law's listed pairs several at a time (AVX2: four, AVX-512: eight), for the linear and
// Hertz-Mindlin laws between spheres of one material, with or without rolling resistance: every
// case but mixed materials. Each lane does the operations of linear_pair_force or
// hertz_mindlin_pair_force, pair_result and update_rolling_moment (contact_linear.hpp,
// contact_hertz_mindlin.hpp, contact_kinematics.hpp, contact_rolling.hpp) in the same order, without fused multiply-adds, so every pair's forces and spring carry the scalar
// code's bits; the force stage then adds them in its own order (forces.cpp). A binary built for any
// x86-64 chooses the widest kernel the CPU has, at run time.
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string_view>

#include "vec3.hpp"

namespace demcal {

struct SphereAdvance;  // sphere_advance.hpp

// What the kernel reads, taken from the State and the Model's law.
struct PairInputs {
  bool hertz_mindlin;  // else linear
  const Vec3* pos;
  const Vec3* vel;
  const Vec3* ang;
  const double* rad;
  const uint32_t* partner;
  Vec3* shear;  // updated in place: the touching pairs' springs, the others cleared
  uint32_t pairs;
  double tan_phi, dt;
  double young_pa, stiffness_ratio;                  // linear: kn = 2 E R1 R2 / (R1 + R2), ks = ratio kn
  double effective_young_pa, effective_shear_pa;     // hertz_mindlin: E*, G*
  // Rolling resistance (contact_rolling.hpp); rolling null without it.
  Vec3* rolling;           // updated in place: the touching pairs' moments, the others cleared
  bool rolling_constant;   // yade_mindlin: kr = rolling_kr, lever (R1 + R2)/2; else relative, lever min(R1, R2)
  double rolling_kr;
  double rolling_factor;   // relative: kr = factor x (linear: kn; hertz_mindlin: ks) x R1 x R2
  double rolling_eta;      // the limit eta |Fn| lever
};

// The results of a batch of consecutive pair slots [k0, k0 + count), index k - k0. row[k - k0] is
// the slot's sphere i; the caller fills it. Room for kPairBatchSlots plus a partial group.
inline constexpr uint32_t kPairBatchSlots = 256;
struct PairBatch {
  static constexpr uint32_t kRoom = kPairBatchSlots + 8;  // a multiple of 8: each row stays 64-byte aligned
  alignas(64) double force_on_i[3][kRoom];
  alignas(64) double torque_i[3][kRoom];
  alignas(64) double torque_j[3][kRoom];
  alignas(64) double normal_force_n[kRoom];
  alignas(64) uint32_t row[kRoom];
  uint8_t touching[kRoom];
};

// The pair kernels, narrowest first. Every one gives the same bits.
enum class PairKernel { scalar, avx2, avx512 };
const char* pair_kernel_name(PairKernel kernel);
std::optional<PairKernel> pair_kernel_named(std::string_view name);  // "scalar", "avx2", "avx512"
// The widest this CPU has; the force stage uses it unless set_pair_kernel chose another.
PairKernel best_pair_kernel();
PairKernel pair_kernel();
// For this process (the tests compare the kernels' bits, the bench times them); throws
// std::invalid_argument for a kernel wider than best_pair_kernel().
void set_pair_kernel(PairKernel kernel);
// DEMCAL_PAIR_KERNEL from the environment, when set (the app and the bench read it, so that any
// command can be run on a narrower kernel); throws std::invalid_argument naming the variable for an
// unknown name or a kernel this CPU lacks.
void set_pair_kernel_from_environment();

// Fills out for slots [k0, k0 + count), count <= kPairBatchSlots, and updates their springs, with
// the kernel in use. Only call when pair_kernel() is not scalar.
void law_pairs(const PairInputs& in, uint32_t k0, uint32_t count, PairBatch& out);

// SphereAdvance::operator() with x, y and z in three AVX2 lanes (the same operations on each
// component), for the passes that use a kernel. Only call when pair_kernel() is not scalar.
double advance_sphere_simd(const SphereAdvance& advance, size_t i);

}  // namespace demcal
