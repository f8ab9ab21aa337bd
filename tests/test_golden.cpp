// Golden runs (engine/physics_id.hpp): short runs of every physics path whose final state hashes
// are pinned beside the physics id. A failure here means results changed: if that was meant, bump
// kPhysicsId and pin the hashes this test prints, in the same commit; if not, the change has a bug.
#include <gtest/gtest.h>
#include <xxhash.h>

#include <cstdio>
#include <cstring>
#include <map>
#include <string>
#include <type_traits>
#include <vector>

#include "heap.hpp"
#include "pair_kernels.hpp"
#include "physics_id.hpp"
#include "shear_box.hpp"
#include "triaxial.hpp"

using namespace demcal;

namespace {

const std::string kBallast = DEMCAL_SOURCE_DIR "/experiments/jimenez/clean_ballast.toml";
const std::string kMixture = DEMCAL_SOURCE_DIR "/experiments/kumara/gravel_sand_30.toml";
const std::string kMcDowell = DEMCAL_SOURCE_DIR "/experiments/mcdowell/scaled_ballast.toml";
const std::string kHertz = DEMCAL_SOURCE_DIR "/experiments/jimenez/clean_ballast_hertz.toml";
const std::string kNgoBallast = DEMCAL_SOURCE_DIR "/experiments/ngo/ballast_triaxial.toml";
const std::string kShearBox = DEMCAL_SOURCE_DIR "/experiments/ngo/fouling_shear_box.toml";

// XXH3-128 over the bytes of plain values, in the order they are added.
class StateHash {
 public:
  StateHash() { XXH3_128bits_reset(state_); }
  ~StateHash() { XXH3_freeState(state_); }
  template <class T>
  void add(const T& v) {
    static_assert(std::is_trivially_copyable_v<T>);
    XXH3_128bits_update(state_, &v, sizeof v);
  }
  template <class T>
  void add(const std::vector<T>& v) {
    static_assert(std::is_trivially_copyable_v<T>);
    add(v.size());
    if (!v.empty()) XXH3_128bits_update(state_, v.data(), v.size() * sizeof(T));
  }
  void add(const std::string& s) {
    add(s.size());
    XXH3_128bits_update(state_, s.data(), s.size());
  }
  std::string hex() const {
    const XXH128_hash_t h = XXH3_128bits_digest(state_);
    char buf[33];
    std::snprintf(buf, sizeof buf, "%016llx%016llx", static_cast<unsigned long long>(h.high64),
                  static_cast<unsigned long long>(h.low64));
    return buf;
  }

 private:
  XXH3_state_t* state_ = XXH3_createState();
};

// Everything that moves or carries history.
void add_state(StateHash& h, const State& s) {
  h.add(s.step), h.add(s.time_s);
  h.add(s.position_m), h.add(s.velocity_m_s), h.add(s.angular_velocity), h.add(s.force_n), h.add(s.torque_nm);
  h.add(s.walls.position_m), h.add(s.walls.inward_speed_m_s), h.add(s.walls.force_n), h.add(s.walls.stiffness_used);
  h.add(s.neighbors.partner), h.add(s.neighbors.shear_force_n), h.add(s.neighbors.rolling_moment_nm);
  if (!s.wall_rolling_moment_nm.empty()) h.add(s.wall_rolling_moment_nm);  // only runs that carry them
  h.add(s.clumps.position_m), h.add(s.clumps.velocity_m_s);
  for (const RigidRotation& r : s.clumps.rotation) h.add(r);
  h.add(s.bonds.rest_distance_m), h.add(s.bonds.broken);
  for (const BondState& b : s.bonds.state)
    h.add(b.normal_force_n), h.add(b.shear_force_n), h.add(b.twist_moment_nm), h.add(b.bending_moment_nm), h.add(b.broken);
}

// The sample of a spec after `steps` steps of isotropic compression (servo walls at sigma3).
std::string compression_hash(const std::string& path, std::vector<Override> o, long steps, uint64_t seed, int threads) {
  o.push_back({"triaxial.max_compression_steps", std::to_string(steps)});
  o.push_back({"triaxial.check_interval_steps", "100"});
  const TriaxialSpec spec = load_spec(path, o);
  Model model;
  State s = prepare_sample(spec, seed, model);
  model.threads = threads;
  const std::string status = compress_isotropically(spec, model, s);
  StateHash h;
  h.add(status), h.add(model.dt_s);
  add_state(h, s);
  return h.hex();
}

std::string triaxial_hash(int threads) {
  const TriaxialSpec spec = load_spec(kBallast, {{"sample.particles", "100"}, {"triaxial.final_axial_strain", "0.01"},
                                                 {"triaxial.strain_rate_per_s", "0.05"}});
  const TriaxialResult r = run_triaxial(spec, 1, {}, threads);
  EXPECT_TRUE(r.ok() && r.shear_steps > 0) << r.outcome.text();  // the golden run covers both phases
  StateHash h;
  h.add(r.outcome.text()), h.add(r.e0), h.add(r.compression_steps), h.add(r.shear_steps), h.add(r.dt_s), h.add(r.curve);
  return h.hex();
}

// A fouled run (fines inserted, grown, relaxed, then sheared), with fines of the ballast's
// material or, given extra, of their own (a second material class).
std::string fouled_hash(int threads, std::vector<Override> extra) {
  std::vector<Override> o{{"sample.particles", "60"}, {"triaxial.final_axial_strain", "0.004"}, {"fouling.vci", "0.1"},
                          {"fouling.density_scale", "100"}, {"fouling.insertion_radius_factor", "0.8"}, {"fouling.growth_steps", "500"}};
  o.insert(o.end(), extra.begin(), extra.end());
  const TriaxialResult r = run_triaxial(load_spec(kBallast, o), 2, {}, threads);
  EXPECT_TRUE(r.ok() && r.fines > 0 && r.shear_steps > 0) << r.outcome.text();
  StateHash h;
  h.add(r.outcome.text()), h.add(r.e0), h.add(r.fines), h.add(r.vci), h.add(r.compression_steps), h.add(r.shear_steps);
  h.add(r.dt_s), h.add(r.curve);
  return h.hex();
}

std::string heap_hash(int threads) {
  HeapOptions o = default_heap_options();
  o.release_speed_m_s = 0.5;
  const HeapResult r = run_heap(load_spec(kBallast, {{"sample.particles", "60"}}), o, 2, {}, threads);
  EXPECT_TRUE(r.ok() && r.release_steps > 0) << r.outcome.text();
  StateHash h;
  h.add(r.outcome.text()), h.add(r.settle_steps), h.add(r.release_steps), h.add(r.sphere_position_m), h.add(r.angle_deg);
  return h.hex();
}

// A direct shear box: consolidation, the split, then the upper half moved (the rigid blocks' path).
std::string shear_box_hash(int threads) {
  const TriaxialSpec spec = load_spec(kShearBox, {{"sample.particles", "150"}, {"sample.diameter_m", "0.008"}});
  const ShearBoxOptions o = load_shear_box_options(
      kShearBox, {{"shear_box.length_m", "0.05"}, {"shear_box.width_m", "0.05"}, {"shear_box.final_shear_strain", "0.01"},
                  {"shear_box.shear_speed_m_s", "0.05"}});
  const ShearBoxResult r = run_shear_box(spec, o, 3, {}, threads);
  EXPECT_TRUE(r.ok() && r.shear_steps > 0) << r.outcome.text();
  StateHash h;
  h.add(r.outcome.text()), h.add(r.e0), h.add(r.height_m), h.add(r.split_height_m), h.add(r.consolidation_steps);
  h.add(r.shear_steps), h.add(r.dt_s), h.add(r.curve);
  return h.hex();
}

// threads: the engine's OpenMP threads per run (Model::threads), which must not change any hash.
std::map<std::string, std::string> golden_runs(int threads = 1) {
  std::map<std::string, std::string> h;
  h["sphere_triaxial"] = triaxial_hash(threads);
  h["binary_mixture"] = compression_hash(kMixture, {{"sample.particles", "300"}}, 400, 3, threads);
  h["clump"] = compression_hash(kBallast, {{"sample.particles", "60"}, {"sample.shape", "\"clump\""},
                                           {"sample.clump_template", "\"kumara_clump4\""}}, 400, 4, threads);
  h["asperity_bonds"] = compression_hash(kMcDowell, {{"sample.particles", "40"}, {"sample.initial_solid_fraction", "0.15"}}, 400, 5, threads);
  h["rolling_resistance"] = compression_hash(
      kBallast, {{"sample.particles", "80"}, {"material.rolling_stiffness", "0.5"}, {"material.rolling_friction", "0.3"}},
      400, 6, threads);
  h["heap"] = heap_hash(threads);
  h["hertz_mindlin"] = compression_hash(kHertz, {{"sample.particles", "80"}}, 400, 7, threads);
  h["hertz_mindlin_rolling"] = compression_hash(
      kHertz, {{"sample.particles", "80"}, {"material.rolling_stiffness", "0.4"}, {"material.rolling_friction", "0.3"}}, 400, 8, threads);
  h["hertz_mindlin_yade_rolling"] = compression_hash(
      kHertz, {{"sample.particles", "80"}, {"material.rolling_convention", "\"yade_mindlin\""},
               {"material.rolling_stiffness_nm_per_rad", "2000"}, {"material.rolling_friction", "0.3"}}, 400, 8, threads);
  h["fouled"] = fouled_hash(threads, {});
  h["fines_own_material"] = fouled_hash(threads, {{"fouling.young_pa", "3e6"}, {"fouling.friction_deg", "12"}, {"fouling.density_kg_m3", "2000"}});
  h["grain_library_grading"] = compression_hash(kNgoBallast, {{"sample.particles", "20"}}, 300, 10, threads);
  h["height_ratio"] = compression_hash(kBallast, {{"sample.particles", "60"}, {"sample.height_ratio", "2"}}, 400, 11, threads);
  h["shear_box"] = shear_box_hash(threads);
  return h;
}

}  // namespace

TEST(Golden, RunsMatchThePinnedHashesOfThisPhysicsId) {
  const std::map<std::string, std::string> now = golden_runs();
  ASSERT_EQ(now.size(), std::size(kGoldenHashes)) << "every golden run has a pinned hash";
  std::string changed, table;
  for (const GoldenHash& g : kGoldenHashes) {
    ASSERT_TRUE(now.count(g.run)) << g.run;
    if (now.at(g.run) != g.xxh3_128) changed += std::string(" ") + g.run;
    table += std::string("    {\"") + g.run + "\", \"" + now.at(g.run) + "\"},\n";
  }
  EXPECT_TRUE(changed.empty()) << "golden runs changed:" << changed << ". Results differ from physics id '" << kPhysicsId
                               << "': if that is meant, bump kPhysicsId in engine/physics_id.hpp and pin these:\n"
                               << table;
}

// Same seed, same state: the golden runs are themselves deterministic within a process.
TEST(Golden, RunsAreRepeatable) {
  EXPECT_EQ(compression_hash(kBallast, {{"sample.particles", "60"}}, 200, 9, 1),
            compression_hash(kBallast, {{"sample.particles", "60"}}, 200, 9, 1));
}

// The engine's threads inside one run (forces.cpp's fixed-order gather, neighbor.cpp's joined row
// blocks, the integrator's order-free maximum) give the serial bits: every golden run, at every
// thread count, has the pinned hash.
TEST(Golden, EveryThreadCountGivesThePinnedHashes) {
  for (int threads : {2, 3, 4}) {
    const std::map<std::string, std::string> now = golden_runs(threads);
    for (const GoldenHash& g : kGoldenHashes) EXPECT_EQ(now.at(g.run), g.xxh3_128) << g.run << " at " << threads << " threads";
  }
}

// The force stage's pair kernel (pair_kernels.hpp) is chosen at run time, the widest the CPU
// has, so another machine may take a narrower one: every kernel this CPU can run must give the
// pinned bits. The tests above ran the widest.
TEST(Golden, EveryPairKernelGivesThePinnedHashes) {
  const PairKernel best = best_pair_kernel();
  if (best == PairKernel::scalar) GTEST_SKIP() << "no SIMD kernel on this CPU: the tests above ran the scalar path";
  std::string changed;
  for (PairKernel k : {PairKernel::scalar, PairKernel::avx2, PairKernel::avx512}) {
    if (static_cast<int>(k) >= static_cast<int>(best)) break;
    set_pair_kernel(k);
    for (int threads : {1, 2}) {
      const std::map<std::string, std::string> now = golden_runs(threads);
      for (const GoldenHash& g : kGoldenHashes)
        if (now.at(g.run) != g.xxh3_128)
          changed += " " + std::string(g.run) + " (" + pair_kernel_name(k) + ", " + std::to_string(threads) + " threads)";
    }
  }
  set_pair_kernel(best);
  EXPECT_TRUE(changed.empty()) << "a narrower pair kernel differs from the pinned hashes:" << changed;
}
