#pragma once
// The linear law's listed pairs four at a time (AVX2), for spheres of one material without rolling
// resistance: the force stage's commonest case. Each lane does the operations of
// linear_pair_force and pair_result (contact_linear.hpp, contact_kinematics.hpp) in the same order,
// without fused multiply-adds, so every pair's forces and spring carry the scalar code's bits; the
// force stage then adds them in its own order (forces.cpp). A binary built for any x86-64 chooses
// this kernel at run time, only where the CPU has AVX2.
#include <cstdint>

#include "vec3.hpp"

namespace demcal {

// What the kernel reads, taken from the State and the Model's law.
struct LinearPairInputs {
  const Vec3* pos;
  const Vec3* vel;
  const Vec3* ang;
  const double* rad;
  const uint32_t* partner;
  Vec3* shear;  // updated in place: the touching pairs' springs, the others cleared
  uint32_t pairs;
  double young_pa, stiffness_ratio, tan_phi, dt;
};

// The results of a batch of consecutive pair slots [k0, k0 + count), index k - k0. row[k - k0] is
// the slot's sphere i; the caller fills it. Room for kPairBatchSlots plus a partial group of four.
inline constexpr uint32_t kPairBatchSlots = 256;
struct PairBatch {
  static constexpr uint32_t kRoom = kPairBatchSlots + 4;
  alignas(32) double force_on_i[3][kRoom];
  alignas(32) double torque_i[3][kRoom];
  alignas(32) double torque_j[3][kRoom];
  alignas(32) double normal_force_n[kRoom];
  alignas(32) uint32_t row[kRoom];
  uint8_t touching[kRoom];
};

// Whether the force stage uses the kernel: the CPU has AVX2, and it is not switched off.
bool simd_pair_kernel_enabled();
// Switches the kernel off or back on (for this process): the tests compare the two paths' bits,
// and the bench times them.
void set_simd_pair_kernel(bool on);

// Fills out for slots [k0, k0 + count), count <= kPairBatchSlots, and updates their springs. Only
// call when simd_pair_kernel_enabled().
void linear_pairs_avx2(const LinearPairInputs& in, uint32_t k0, uint32_t count, PairBatch& out);

}  // namespace demcal
