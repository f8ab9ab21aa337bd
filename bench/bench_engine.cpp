// Engine throughput on a dense packing, for the LAMMPS comparison (bench/run_bench.sh).
//
//   demcal_bench dense N STEPS DATA_FILE
//
// Builds the Jimenez sample at N spheres, compresses it isotropically at zero friction (a dense
// packing, mean coordination above 4) to sigma3, writes it as a LAMMPS data file, then times
// STEPS steps with the walls fixed and 30 degree friction, single thread. Prints one JSON line:
// particle-steps per second, coordination, peak memory and the time per stage.
#include <sys/resource.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "spec.hpp"
#include "triaxial.hpp"

using namespace demcal;

int main(int argc, char** argv) {
  if (argc != 5 || std::string(argv[1]) != "dense") {
    std::fprintf(stderr, "usage: demcal_bench dense N STEPS DATA_FILE\n");
    return 2;
  }
  const long n = std::atol(argv[2]), steps = std::atol(argv[3]);
  const std::string data_file = argv[4];
  TriaxialSpec spec = load_spec(DEMCAL_SOURCE_DIR "/experiments/jimenez/clean_ballast.toml",
                                {{"sample.particles", std::to_string(n)},
                                 {"triaxial.compaction_friction_deg", "0"},
                                 {"triaxial.stability_criterion", "0.01"}});
  Model model;
  State s = prepare_sample(spec, 1, model);
  const std::string bad = compress_isotropically(spec, model, s);
  if (!bad.empty()) {
    std::fprintf(stderr, "compression failed: %s\n", bad.c_str());
    return 1;
  }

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

  // Timed part: fixed walls, shearing friction, the packing at rest under its own contact forces.
  s.friction_tan = std::tan(30.0 * 3.14159265358979323846 / 180.0);
  for (int k = 0; k < 6; ++k) s.walls.mode[k] = WallMode::fixed;
  step(model, s, true);
  const double coordination = coordination_number(s);
  stage_seconds() = StageSeconds{};
  const long builds0 = s.neighbors.builds;
  // Timed in five chunks: the best chunk is a steadier figure on a shared machine than the total.
  const auto t0 = std::chrono::steady_clock::now();
  double best_chunk = INFINITY;
  for (int chunk = 0; chunk < 5; ++chunk) {
    const auto c0 = std::chrono::steady_clock::now();
    for (long k = chunk * steps / 5; k < (chunk + 1) * steps / 5; ++k) step(model, s, false);
    best_chunk = std::min(best_chunk, std::chrono::duration<double>(std::chrono::steady_clock::now() - c0).count());
  }
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  rusage ru{};
  getrusage(RUSAGE_SELF, &ru);
  const double rss = ru.ru_maxrss * 1024.0;
  const StageSeconds& t = stage_seconds();
  std::printf(
      "{\"engine\": \"demcal\", \"particles\": %zu, \"steps\": %ld, \"seconds\": %.4f, \"particle_steps_per_s\": %.4g, "
      "\"best_chunk_particle_steps_per_s\": %.4g, "
      "\"coordination\": %.3f, \"pairs_listed\": %zu, \"rebuilds\": %ld, \"dt_s\": %.6g, \"skin_m\": %.4g, "
      "\"peak_rss_bytes\": %.0f, \"rss_bytes_per_particle\": %.0f, "
      "\"walls_m\": [%.17g, %.17g, %.17g, %.17g, %.17g, %.17g], \"young_pa\": %.6g, \"mean_radius_m\": %.6g, "
      "\"stage_seconds\": {\"neighbors\": %.4f, \"forces\": %.4f, \"walls\": %.4f, \"integrate\": %.4f}}\n",
      s.size(), steps, seconds, s.size() * steps / seconds, s.size() * (steps / 5) / best_chunk, coordination, s.neighbors.partner.size(),
      s.neighbors.builds - builds0, model.dt_s, model.skin_m, rss, rss / s.size(), s.walls.position_m[0],
      s.walls.position_m[1], s.walls.position_m[2], s.walls.position_m[3], s.walls.position_m[4], s.walls.position_m[5],
      model.law.young_pa, 0.5 * spec.sizes.diameter_m, t.neighbors, t.forces, t.walls,
      t.integrate);
  return 0;
}
