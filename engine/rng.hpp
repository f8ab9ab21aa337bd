#pragma once
// Deterministic random streams. Every consumer of randomness (sizes, cloud positions, ...) gets
// its own stream derived from (seed, stream id), so adding a consumer never shifts another's draws
// and results do not depend on thread count or order. xoshiro256** seeded through splitmix64
// (Blackman & Vigna); chosen over std::mt19937 because its output is specified bit for bit and
// std distributions are not portable across standard libraries.
#include <cstdint>

namespace demcal {

inline uint64_t splitmix64(uint64_t& s) {
  uint64_t z = (s += 0x9E3779B97F4A7C15ULL);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  return z ^ (z >> 31);
}

enum class RngStream : uint64_t { sizes = 1, cloud = 2, shuffle = 3, fines = 4, templates = 5 };

class Rng {
 public:
  Rng(uint64_t seed, RngStream stream) {
    uint64_t s = seed * 0xD1B54A32D192ED03ULL ^ (static_cast<uint64_t>(stream) * 0x8CB92BA72F3D8DD7ULL);
    for (auto& w : s_) w = splitmix64(s);
  }
  uint64_t next() {
    const uint64_t result = rotl(s_[1] * 5, 7) * 9;
    const uint64_t t = s_[1] << 17;
    s_[2] ^= s_[0]; s_[3] ^= s_[1]; s_[1] ^= s_[2]; s_[0] ^= s_[3];
    s_[2] ^= t; s_[3] = rotl(s_[3], 45);
    return result;
  }
  // Uniform in [0, 1), 53 random bits.
  double uniform() { return static_cast<double>(next() >> 11) * 0x1.0p-53; }
  double uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }

 private:
  static uint64_t rotl(uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }
  uint64_t s_[4];
};

}  // namespace demcal
