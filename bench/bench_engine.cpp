// Engine throughput on a dense packing, for the LAMMPS comparison (bench/run_bench.sh), and the
// engine's threads against one thread on the same packing.
//
//   demcal_bench dense N STEPS DATA_FILE [THREADS]
//   demcal_bench threads N STEPS T1,T2,... PAIRS
//   demcal_bench protocol N STRAIN THREADS
//   demcal_bench shear SPEC STRAIN SEED [KEY=VALUE ...]
//   demcal_bench voidfill N SIZE_RATIO SEED
//   demcal_bench replay DATA_FILE WARMUP STEPS [--resort]
//
// Builds the Jimenez sample at N spheres, compresses it isotropically at zero friction (a dense
// packing, mean coordination above 4) to sigma3, writes it as a LAMMPS data file, then times
// STEPS steps with the walls fixed and 30 degree friction, on THREADS OpenMP threads (default 1;
// compression as well). Prints one JSON line: particle-steps per second, coordination, peak
// memory, the time per stage, and a hash of the final state (equal for every thread count).
//
// threads: the same packing, then PAIRS rounds that each run STEPS steps from it at every thread
// count in turn (alternated, so that a slow spell of a shared machine hits all counts alike).
// Prints one JSON line: per count the rates and final-state hashes of every round, and the median
// speed-up over the first count. The hashes must agree (the engine's results do not depend on the
// thread count).
//
// protocol: the whole triaxial test of the Jimenez spec at N spheres to the axial STRAIN on THREADS
// engine threads. Prints one JSON line: wall time per phase and per engine stage.
//
// shear: any triaxial spec (with the overrides) run on one thread to the axial STRAIN; prints one
// JSON line: grains and spheres, the shear phase's sphere-steps per second and its time per engine
// stage (a clump's rotation and the placing of its members are "integrate"). For clump grains
// against plain spheres at the same sphere count (bench/clump_rate.py).
//
// voidfill: the Jimenez skeleton at N spheres compressed to sigma3, then fines of D/SIZE_RATIO
// inserted by random sequential addition (fouling's method, 2000 tries each) until one finds no
// room. Prints one JSON line: the fines' solid fraction of the voids reached, i.e. the most that
// direct insertion gives (the fouling keys' limit, experiments/spec.cpp).
//
// replay: a packing that `dense` wrote (its LAMMPS data file), rebuilt without compressing it
// again, WARMUP steps with fixed walls and 30 degree friction, then STEPS steps inside callgrind's
// instrumentation requests: for cache-miss counts per particle-step that do not depend on the
// machine's noise (valgrind --tool=callgrind --cache-sim=yes --instr-atstart=no; natively the
// requests do nothing). Prints one JSON line with the native rate.
//
// DEMCAL_PAIR_KERNEL=scalar|avx2|avx512 in the environment chooses the force stage's pair kernel
// (default: the widest the CPU has), for every mode, so that the kernels can be timed against each
// other (bench/ab_replay.py) with the same hashes. The JSON line names the kernel.
#include <sys/resource.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include <xxhash.h>

#if __has_include(<valgrind/callgrind.h>)
#include <valgrind/callgrind.h>
#else
#define CALLGRIND_START_INSTRUMENTATION
#define CALLGRIND_STOP_INSTRUMENTATION
#endif

#include "spec.hpp"
#include "fouling.hpp"
#include "triaxial.hpp"
#include "pair_kernels.hpp"
#include "vec3.hpp"

using namespace demcal;

namespace {

// The Jimenez sample at n spheres compressed at zero friction to sigma3 (a dense packing), then
// set for the timed part: fixed walls, 30 degree friction, at rest under its own contact forces.
struct Packing {
  TriaxialSpec spec;
  Model model;
  State state;
};
Packing dense_packing(long n, int threads) {
  Packing p;
  p.spec = load_spec(DEMCAL_SOURCE_DIR "/experiments/jimenez/clean_ballast.toml",
                     {{"sample.particles", std::to_string(n)},
                      {"triaxial.compaction_friction_deg", "0"},
                      {"triaxial.stability_criterion", "0.01"}});
  p.state = prepare_sample(p.spec, 1, p.model);
  p.model.threads = threads;  // compression too: the packing is the same for every count
  const std::string bad = compress_isotropically(p.spec, p.model, p.state);
  if (!bad.empty()) {
    std::fprintf(stderr, "compression failed: %s\n", bad.c_str());
    std::exit(1);
  }
  p.state.friction_tan = std::tan(30.0 * kPi / 180.0);
  for (int k = 0; k < 6; ++k) p.state.walls.mode[k] = WallMode::fixed;
  return p;
}

unsigned long long state_hash(const State& s) {
  XXH3_state_t* hash = XXH3_createState();
  XXH3_64bits_reset(hash);
  XXH3_64bits_update(hash, s.position_m.data(), s.size() * sizeof(Vec3));
  XXH3_64bits_update(hash, s.velocity_m_s.data(), s.size() * sizeof(Vec3));
  XXH3_64bits_update(hash, s.angular_velocity.data(), s.size() * sizeof(Vec3));
  XXH3_64bits_update(hash, s.walls.force_n.data(), sizeof s.walls.force_n);
  const unsigned long long h = XXH3_64bits_digest(hash);
  XXH3_freeState(hash);
  return h;
}

struct Timing {
  double seconds, rate, best_chunk_rate;
  long rebuilds;
  StageSeconds stages;
};
// Times `steps` steps in five chunks: the best chunk is a steadier figure on a shared machine than the total.
Timing time_steps(const Model& model, State& s, long steps) {
  stage_seconds() = StageSeconds{};
  const long builds0 = s.neighbors.builds;
  const auto t0 = std::chrono::steady_clock::now();
  double best_chunk = INFINITY;
  for (int chunk = 0; chunk < 5; ++chunk) {
    const auto c0 = std::chrono::steady_clock::now();
    for (long k = chunk * steps / 5; k < (chunk + 1) * steps / 5; ++k) step(model, s, false);
    best_chunk = std::min(best_chunk, std::chrono::duration<double>(std::chrono::steady_clock::now() - c0).count());
  }
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const double n = static_cast<double>(s.size());
  return {seconds, n * steps / seconds, n * (steps / 5) / best_chunk, s.neighbors.builds - builds0, stage_seconds()};
}

double peak_rss_bytes() {
  rusage ru{};
  getrusage(RUSAGE_SELF, &ru);
  return ru.ru_maxrss * 1024.0;
}

int dense(long n, long steps, const std::string& data_file, int threads) {
  Packing p = dense_packing(n, threads);
  const TriaxialSpec& spec = p.spec;
  const Model& model = p.model;
  State& s = p.state;
  FILE* f = std::fopen(data_file.c_str(), "w");
  if (!f) {
    std::fprintf(stderr, "%s: cannot write\n", data_file.c_str());
    return 1;
  }
  std::fprintf(f, "demcal dense packing, %ld spheres (atom_style sphere: id type diameter density x y z)\n\n", n);
  std::fprintf(f, "%zu atoms\n1 atom types\n\n", s.size());
  // The box is the walls padded by a diameter, so that LAMMPS never loses an atom at its fixed
  // boundary; the walls themselves are passed to LAMMPS as planes at the wall positions.
  const double pad = spec.sizes.diameter_m;
  for (int a = 0; a < 3; ++a)
    std::fprintf(f, "%.17g %.17g %clo %chi\n", s.walls.position_m[2 * a] - pad, s.walls.position_m[2 * a + 1] + pad,
                 "xyz"[a], "xyz"[a]);
  std::fprintf(f, "\nAtoms # sphere\n\n");
  for (size_t i = 0; i < s.size(); ++i)
    std::fprintf(f, "%zu 1 %.17g %.17g %.17g %.17g %.17g\n", i + 1, 2 * s.radius_m[i], model.density_kg_m3,
                 s.position_m[i].x, s.position_m[i].y, s.position_m[i].z);
  std::fclose(f);

  step(model, s, true);
  const double coordination = coordination_number(s);
  const Timing t = time_steps(model, s, steps);
  const double rss = peak_rss_bytes();
  std::printf(
      "{\"engine\": \"demcal\", \"pair_kernel\": \"%s\", \"threads\": %d, \"state_hash\": \"%016llx\", \"particles\": %zu, \"steps\": %ld, "
      "\"seconds\": %.4f, \"particle_steps_per_s\": %.4g, \"best_chunk_particle_steps_per_s\": %.4g, "
      "\"coordination\": %.3f, \"pairs_listed\": %zu, \"rebuilds\": %ld, \"dt_s\": %.6g, \"skin_m\": %.4g, "
      "\"peak_rss_bytes\": %.0f, \"rss_bytes_per_particle\": %.0f, "
      "\"walls_m\": [%.17g, %.17g, %.17g, %.17g, %.17g, %.17g], \"young_pa\": %.6g, \"mean_radius_m\": %.6g, "
      "\"stage_seconds\": {\"neighbors\": %.4f, \"forces\": %.4f, \"walls\": %.4f, \"integrate\": %.4f}}\n",
      demcal::pair_kernel_name(demcal::pair_kernel()), threads, state_hash(s), s.size(), steps, t.seconds, t.rate, t.best_chunk_rate, coordination,
      s.neighbors.partner.size(), t.rebuilds, model.dt_s, model.skin_m, rss, rss / s.size(), s.walls.position_m[0],
      s.walls.position_m[1], s.walls.position_m[2], s.walls.position_m[3], s.walls.position_m[4], s.walls.position_m[5],
      model.law.young_pa, 0.5 * spec.sizes.diameter_m, t.stages.neighbors, t.stages.forces, t.stages.walls,
      t.stages.integrate);
  return 0;
}

int threads_mode(long n, long steps, const std::vector<int>& counts, int pairs) {
  Packing p = dense_packing(n, *std::max_element(counts.begin(), counts.end()));
  step(p.model, p.state, true);
  std::vector<std::vector<double>> rates(counts.size());
  std::vector<std::vector<unsigned long long>> hashes(counts.size());
  std::vector<StageSeconds> stages(counts.size());  // of the last round
  for (int r = 0; r < pairs; ++r)
    for (size_t c = 0; c < counts.size(); ++c) {
      Model model = p.model;
      model.threads = counts[c];
      State s = p.state;
      const Timing t = time_steps(model, s, steps);
      rates[c].push_back(t.rate);
      stages[c] = t.stages;
      hashes[c].push_back(state_hash(s));
    }
  auto median = [](std::vector<double> v) {
    std::sort(v.begin(), v.end());
    return v.size() % 2 ? v[v.size() / 2] : 0.5 * (v[v.size() / 2 - 1] + v[v.size() / 2]);
  };
  bool same = true;
  for (const auto& h : hashes)
    for (unsigned long long x : h) same = same && x == hashes[0][0];
  std::printf("{\"engine\": \"demcal\", \"particles\": %zu, \"steps\": %ld, \"pairs\": %d, \"hashes_identical\": %s, \"counts\": [",
              p.state.size(), steps, pairs, same ? "true" : "false");
  for (size_t c = 0; c < counts.size(); ++c) {
    std::vector<double> speedup;
    for (int r = 0; r < pairs; ++r) speedup.push_back(rates[c][r] / rates[0][r]);
    std::printf("%s{\"threads\": %d, \"median_particle_steps_per_s\": %.4g, \"median_speedup\": %.3f, \"rates\": [", c ? ", " : "",
                counts[c], median(rates[c]), median(speedup));
    for (int r = 0; r < pairs; ++r) std::printf("%s%.4g", r ? ", " : "", rates[c][r]);
    const StageSeconds& t = stages[c];
    std::printf("], \"state_hash\": \"%016llx\", \"stage_seconds\": {\"neighbors\": %.4f, \"forces\": %.4f, \"bonds\": %.4f, "
                "\"walls\": %.4f, \"integrate\": %.4f}}",
                hashes[c][0], t.neighbors, t.forces, t.bonds, t.walls, t.integrate);
  }
  std::printf("], \"peak_rss_bytes\": %.0f}\n", peak_rss_bytes());
  return same ? 0 : 1;
}

int protocol(long n, double strain, int threads) {
  const TriaxialSpec spec = load_spec(DEMCAL_SOURCE_DIR "/experiments/jimenez/clean_ballast.toml",
                                      {{"sample.particles", std::to_string(n)},
                                       {"triaxial.final_axial_strain", std::to_string(strain)}});
  stage_seconds() = StageSeconds{};
  const TriaxialResult r = run_triaxial(spec, 1, {}, threads);
  const StageSeconds& t = stage_seconds();
  std::printf("{\"engine\": \"demcal\", \"threads\": %d, \"particles\": %zu, \"status\": \"%s\", \"wall_seconds\": %.3f, "
              "\"shear_wall_seconds\": %.3f, \"compression_steps\": %ld, \"shear_steps\": %ld, "
              "\"stage_seconds\": {\"neighbors\": %.4f, \"forces\": %.4f, \"bonds\": %.4f, \"walls\": %.4f, \"integrate\": %.4f}}\n",
              threads, r.particles, r.outcome.text().c_str(), r.wall_seconds, r.shear_wall_seconds, r.compression_steps,
              r.shear_steps, t.neighbors, t.forces, t.bonds, t.walls, t.integrate);
  return r.ok() ? 0 : 1;
}

int shear(const std::string& spec_path, double strain, uint64_t seed, const std::vector<Override>& overrides) {
  std::vector<Override> all = overrides;
  all.push_back({"triaxial.final_axial_strain", std::to_string(strain)});
  const TriaxialSpec spec = load_spec(spec_path, all);
  stage_seconds() = StageSeconds{};
  StageSeconds at_shear_start;
  bool started = false;
  // The observer sees the first curve row at zero strain, after compression: the stages from there on are the shear phase's.
  const ShearObserver observer = [&](const Model&, const State&, const CurveRow&) {
    if (!started) at_shear_start = stage_seconds(), started = true;
  };
  const TriaxialResult r = run_triaxial(spec, seed, {}, 1, observer);
  const StageSeconds& t = stage_seconds();
  const StageSeconds& a = at_shear_start;
  const double rate = r.shear_wall_seconds > 0 ? static_cast<double>(r.spheres) * r.shear_steps / r.shear_wall_seconds : 0;
  std::printf("{\"spec\": \"%s\", \"seed\": %llu, \"grains\": %zu, \"spheres\": %zu, \"status\": \"%s\", \"dt_s\": %.4g, "
              "\"shear_steps\": %ld, \"shear_neighbor_builds\": %ld, \"shear_wall_seconds\": %.3f, \"shear_sphere_steps_per_s\": %.4g, "
              "\"shear_stage_seconds\": {\"neighbors\": %.4f, \"forces\": %.4f, \"bonds\": %.4f, \"walls\": %.4f, \"integrate\": %.4f}}\n",
              spec_path.c_str(), static_cast<unsigned long long>(seed), r.particles, r.spheres, r.outcome.text().c_str(), r.dt_s,
              r.shear_steps, r.shear_neighbor_builds, r.shear_wall_seconds, rate, t.neighbors - a.neighbors, t.forces - a.forces,
              t.bonds - a.bonds, t.walls - a.walls, t.integrate - a.integrate);
  return r.ok() ? 0 : 1;
}

int voidfill(long n, double size_ratio, uint64_t seed) {
  const TriaxialSpec spec = load_spec(DEMCAL_SOURCE_DIR "/experiments/jimenez/clean_ballast.toml",
                                      {{"sample.particles", std::to_string(n)}});
  Model model;
  State s = prepare_sample(spec, seed, model);
  if (std::string bad = compress_isotropically(spec, model, s); !bad.empty()) {
    std::fprintf(stderr, "%s\n", bad.c_str());
    return 1;
  }
  const double voids = s.walls.volume() - s.solid_volume_m3;
  const double d_f = spec.sizes.diameter_m / size_ratio;
  // Ask for more fines than the voids hold: insertion stops at the first that finds no room.
  const size_t ask = static_cast<size_t>(fines_for_vci(1.0, voids, 0.0, d_f, 0.0));
  Rng rng(seed, RngStream::fines);
  Vec3 lo, hi;
  for (int a = 0; a < 3; ++a) lo[a] = s.walls.position_m[2 * a], hi[a] = s.walls.position_m[2 * a + 1];
  const auto t0 = std::chrono::steady_clock::now();
  const std::vector<Vec3> placed = place_in_voids(s, std::vector<double>(ask, 0.5 * d_f), lo, hi, rng, 2000);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const double solid = static_cast<double>(placed.size()) * kPi / 6.0 * d_f * d_f * d_f;
  std::printf("{\"particles\": %ld, \"size_ratio\": %g, \"seed\": %llu, \"skeleton_void_ratio\": %.4f, \"fines_placed\": %zu, "
              "\"solid_fraction_of_voids\": %.4f, \"seconds\": %.2f}\n",
              n, size_ratio, static_cast<unsigned long long>(seed), void_ratio(s), placed.size(), solid / voids, seconds);
  return 0;
}

// resort: the spheres re-sorted along the Morton curve on the file's positions (cells one minimum
// radius wide, as make_state sorts the cloud), to time what a re-sort after compression would buy.
int replay(const std::string& data_file, long warmup, long steps, bool resort) {
  std::FILE* f = std::fopen(data_file.c_str(), "r");
  if (!f) {
    std::fprintf(stderr, "%s: cannot read\n", data_file.c_str());
    return 2;
  }
  const TriaxialSpec spec = load_spec(DEMCAL_SOURCE_DIR "/experiments/jimenez/clean_ballast.toml", {});
  char line[512];
  double box[6] = {0, 0, 0, 0, 0, 0};
  long atoms = 0;
  bool in_atoms = false;
  std::vector<double> radii;
  std::vector<Vec3> centres;
  while (std::fgets(line, sizeof line, f)) {
    long n = 0;
    double lo = 0, hi = 0, d = 0, rho = 0;
    Vec3 x;
    int type = 0;
    char axis = 0;
    if (!in_atoms && std::strstr(line, " atoms") && std::sscanf(line, "%ld", &n) == 1) atoms = n;
    else if (!in_atoms && std::sscanf(line, "%lf %lf %clo", &lo, &hi, &axis) == 3 && axis >= 'x' && axis <= 'z')
      box[2 * (axis - 'x')] = lo, box[2 * (axis - 'x') + 1] = hi;
    else if (std::strncmp(line, "Atoms", 5) == 0) in_atoms = true;
    else if (in_atoms && std::sscanf(line, "%ld %d %lf %lf %lf %lf %lf", &n, &type, &d, &rho, &x.x, &x.y, &x.z) == 7)
      radii.push_back(0.5 * d), centres.push_back(x);
  }
  std::fclose(f);
  if (atoms == 0 || static_cast<long>(radii.size()) != atoms) {
    std::fprintf(stderr, "%s: expected %ld atoms of a demcal_bench dense data file, read %zu\n", data_file.c_str(), atoms, radii.size());
    return 2;
  }
  if (resort) {
    const double rmin = *std::min_element(radii.begin(), radii.end());
    const std::vector<size_t> order = morton_order(centres, Vec3{box[0], box[2], box[4]}, rmin);
    std::vector<double> r2(radii.size());
    std::vector<Vec3> c2(centres.size());
    for (size_t k = 0; k < order.size(); ++k) r2[k] = radii[order[k]], c2[k] = centres[order[k]];
    radii.swap(r2), centres.swap(c2);
  }
  Model model = build_model(spec, radii);
  State s;
  for (size_t i = 0; i < radii.size(); ++i) {
    const SphereMass m = sphere_mass(radii[i], model.density_kg_m3);
    s.add_sphere(radii[i], m.inv_mass, m.inv_inertia, centres[i]);
    s.solid_volume_m3 += m.volume_m3;
  }
  const double pad = spec.sizes.diameter_m;  // as dense wrote the box
  for (int w = 0; w < 6; ++w) s.walls.position_m[w] = box[w] + (w % 2 == 0 ? pad : -pad), s.walls.mode[w] = WallMode::fixed;
  s.friction_tan = std::tan(30.0 * kPi / 180.0);
  build_neighbors(model, s);
  for (long k = 0; k < warmup; ++k) step(model, s, false);
  const auto t0 = std::chrono::steady_clock::now();
  CALLGRIND_START_INSTRUMENTATION;
  for (long k = 0; k < steps; ++k) step(model, s, false);
  CALLGRIND_STOP_INSTRUMENTATION;
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  step(model, s, true);
  std::printf("{\"engine\": \"demcal\", \"pair_kernel\": \"%s\", \"mode\": \"replay\", \"particles\": %zu, \"warmup\": %ld, \"steps\": %ld, "
              "\"pairs_listed\": %zu, \"coordination\": %.3f, \"seconds\": %.4f, \"particle_steps_per_s\": %.4g, "
              "\"state_hash\": \"%016llx\"}\n",
              demcal::pair_kernel_name(demcal::pair_kernel()), s.size(), warmup, steps, s.neighbors.partner.size(), coordination_number(s), seconds,
              static_cast<double>(s.size()) * steps / seconds, state_hash(s));
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    demcal::set_pair_kernel_from_environment();
  } catch (const std::invalid_argument& e) {
    std::fprintf(stderr, "%s\n", e.what());
    return 2;
  }
  const std::string mode = argc > 1 ? argv[1] : "";
  if (mode == "dense" && (argc == 5 || argc == 6))
    return dense(std::atol(argv[2]), std::atol(argv[3]), argv[4], argc == 6 ? std::atoi(argv[5]) : 1);
  if (mode == "threads" && argc == 6) {
    std::vector<int> counts;
    for (const char* c = argv[4]; *c;) {
      char* end;
      counts.push_back(static_cast<int>(std::strtol(c, &end, 10)));
      c = *end == ',' ? end + 1 : end;
      if (counts.back() < 1 || (*end && *end != ',')) break;
    }
    if (!counts.empty() && counts.back() >= 1) return threads_mode(std::atol(argv[2]), std::atol(argv[3]), counts, std::atoi(argv[5]));
  }
  if (mode == "protocol" && argc == 5) return protocol(std::atol(argv[2]), std::atof(argv[3]), std::atoi(argv[4]));
  if (mode == "shear" && argc >= 5) {
    try {
      std::vector<Override> overrides;
      for (int k = 5; k < argc; ++k) overrides.push_back(parse_override(argv[k]));
      return shear(argv[2], std::atof(argv[3]), std::strtoull(argv[4], nullptr, 10), overrides);
    } catch (const std::exception& e) {
      std::fprintf(stderr, "demcal_bench shear: %s\n", e.what());
      return 2;
    }
  }
  if (mode == "voidfill" && argc == 5) return voidfill(std::atol(argv[2]), std::atof(argv[3]), std::strtoull(argv[4], nullptr, 10));
  if (mode == "replay" && (argc == 5 || (argc == 6 && std::string(argv[5]) == "--resort")))
    return replay(argv[2], std::atol(argv[3]), std::atol(argv[4]), argc == 6);
  std::fprintf(stderr,
               "usage: demcal_bench dense N STEPS DATA_FILE [THREADS]\n       demcal_bench threads N STEPS T1,T2,... PAIRS\n"
               "       demcal_bench protocol N STRAIN THREADS\n       demcal_bench shear SPEC STRAIN SEED [KEY=VALUE ...]\n"
               "       demcal_bench voidfill N SIZE_RATIO SEED\n"
               "       demcal_bench replay DATA_FILE WARMUP STEPS [--resort]\n");
  return 2;
}
