#pragma once
// Hand-built States for the analytic engine tests, and an empty folder for the tests that write files.
#include <unistd.h>

#include <filesystem>
#include <string>
#include <vector>

#include "engine.hpp"
#include "vec3.hpp"

namespace demcal::testing {

// An empty folder of this name (and the process id) under the system's temporary folder.
inline std::filesystem::path fresh_dir(const std::string& name) {
  const std::filesystem::path d = std::filesystem::temp_directory_path() / ("demcal_test_" + name + "_" + std::to_string(::getpid()));
  std::filesystem::remove_all(d);
  std::filesystem::create_directories(d);
  return d;
}


inline Model plain_model(double young = 1e7, double ratio = 0.25, double damping = 0.0) {
  Model m;
  m.law.young_pa = young;
  m.law.stiffness_ratio = ratio;
  m.density_kg_m3 = 2600;
  m.damping = damping;
  m.dt_s = 1e-5;
  m.skin_m = 0.01;
  return m;
}

// The Hertz-Mindlin law at Young's modulus young and Poisson's ratio nu, dt 1e-6 s.
inline Model hertz_model(double young = 1e9, double nu = 0.25) {
  Model m = plain_model(young);
  m.law.kind = ContactLawKind::hertz_mindlin;
  m.law.poisson_ratio = nu;
  m.dt_s = 1e-6;
  return m;
}

// Particles in the given order (no spatial sort), walls fixed at [lo, hi] on every axis.
inline State manual_state(const Model& m, const std::vector<double>& radii, const std::vector<Vec3>& pos, double lo,
                          double hi) {
  State s;
  for (size_t i = 0; i < radii.size(); ++i) {
    const SphereMass sm = sphere_mass(radii[i], m.density_kg_m3);
    s.add_sphere(radii[i], sm.inv_mass, sm.inv_inertia, pos[i]);
    s.solid_volume_m3 += sm.volume_m3;
  }
  for (int w = 0; w < 6; ++w) s.walls.position_m[w] = (w % 2 == 0) ? lo : hi, s.walls.mode[w] = WallMode::fixed;
  build_neighbors(m, s);
  return s;
}

}  // namespace demcal::testing
