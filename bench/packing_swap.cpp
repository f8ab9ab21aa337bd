// Swaps packings between demcal and YADE, to tell whether a difference between the engines is made
// while compacting or while shearing (docs/validation/engine-against-yade.md, "The loose calibration sample").
//
//   demcal_packing_swap compact SPEC SEED PACKING.csv [section.key=value ...]
//       compacts the sample as `demcal run` does and writes its spheres and walls;
//   demcal_packing_swap shear SPEC PACKING.csv OUTDIR [section.key=value ...]
//       shears the packing in a file (this tool's or simulators/yade/triaxial.py packing_out=) as
//       `demcal run` shears, and writes OUTDIR/curve.csv;
//   demcal_packing_swap cloud SPEC SEED CLOUD.csv [section.key=value ...]
//       writes the loose cloud a run starts from, in the same format (walls: the cloud's box);
//   demcal_packing_swap run SPEC CLOUD.csv OUTDIR [section.key=value ...]
//       compacts a cloud in a file (this tool's or triaxial.py cloud_out=), then shears it.
//
// The file, in demcal's axes (axial z): "# walls x0 x1 y0 y1 z0 z1" then "x_m,y_m,z_m,radius_m" rows.
// Only positions and radii cross: velocities start at zero and contacts start without shear force,
// in both engines, so a packing sheared where it was made is the control.
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

#include "run_outputs.hpp"
#include "triaxial.hpp"

using namespace demcal;

namespace {

std::vector<Override> overrides_from(int argc, char** argv, int first) {
  std::vector<Override> out;
  for (int k = first; k < argc; ++k) out.push_back(parse_override(argv[k]));
  return out;
}

void write_packing(const State& s, const std::string& path) {
  std::ofstream f(path);
  f.precision(17);
  f << "# walls";
  for (int w = 0; w < 6; ++w) f << ' ' << s.walls.position_m[w];
  f << "\nx_m,y_m,z_m,radius_m\n";
  for (size_t i = 0; i < s.size(); ++i)
    f << s.position_m[i].x << ',' << s.position_m[i].y << ',' << s.position_m[i].z << ',' << s.radius_m[i] << '\n';
  if (!f) throw std::runtime_error(path + ": cannot write");
}

// The packing moved so that the lower walls stand at 0, as make_state puts them.
Cloud read_packing(const std::string& path) {
  std::ifstream f(path);
  if (!f) throw std::runtime_error(path + ": cannot open");
  std::string line;
  std::getline(f, line);
  std::istringstream head(line);
  std::string hash, word;
  double walls[6];
  head >> hash >> word;
  for (double& w : walls) head >> w;
  if (hash != "#" || word != "walls" || !head) throw std::runtime_error(path + ": line 1: expected '# walls x0 x1 y0 y1 z0 z1'");
  std::getline(f, line);
  Cloud c;
  c.box_m = {walls[1] - walls[0], walls[3] - walls[2], walls[5] - walls[4]};
  for (int row = 3; std::getline(f, line); ++row) {
    double x, y, z, r;
    char c1, c2, c3;
    std::istringstream in(line);
    if (!(in >> x >> c1 >> y >> c2 >> z >> c3 >> r))
      throw std::runtime_error(path + ": line " + std::to_string(row) + ": expected x_m,y_m,z_m,radius_m");
    c.centre_m.push_back({x - walls[0], y - walls[2], z - walls[4]});
    c.radius_m.push_back(r);
  }
  return c;
}

int usage() {
  std::cerr << "usage: demcal_packing_swap compact SPEC SEED PACKING.csv [section.key=value ...]\n"
               "       demcal_packing_swap shear SPEC PACKING.csv OUTDIR [section.key=value ...]\n"
               "       demcal_packing_swap cloud SPEC SEED CLOUD.csv [section.key=value ...]\n"
               "       demcal_packing_swap run SPEC CLOUD.csv OUTDIR [section.key=value ...]\n";
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 5) return usage();
  const std::string mode = argv[1];
  try {
    const TriaxialSpec spec = load_spec(argv[2], overrides_from(argc, argv, 5));
    if (spec.shape != "sphere" || spec.fouling.enabled())
      throw std::runtime_error(std::string(argv[2]) + ": spheres only (no clumps, no fines)");
    Model model;
    if (mode == "compact") {
      State s = prepare_sample(spec, std::stoull(argv[3]), model);
      if (std::string bad = compress_isotropically(spec, model, s); !bad.empty()) throw std::runtime_error(bad);
      write_packing(s, argv[4]);
      std::printf("compacted: e0 %.4f, %ld steps\n", void_ratio(s), s.step);
    } else if (mode == "cloud") {
      write_packing(prepare_sample(spec, std::stoull(argv[3]), model), argv[4]);
    } else if (mode == "shear" || mode == "run") {
      const Cloud cloud = read_packing(argv[3]);
      model = build_model(spec, cloud.radius_m);
      State s = make_state(model, cloud);
      if (mode == "run")
        if (std::string bad = compress_isotropically(spec, model, s); !bad.empty()) throw std::runtime_error(bad);
      TriaxialResult res;
      res.e0 = void_ratio(s);
      if (std::string bad = shear_triaxially(spec, model, s, res); !bad.empty()) throw std::runtime_error(bad);
      std::filesystem::create_directories(argv[4]);
      write_curve_csv(std::string(argv[4]) + "/curve.csv", res.curve);
      double q_peak = 0;
      for (const CurveRow& r : res.curve) q_peak = std::max(q_peak, r.q_pa);
      std::printf("sheared: e0 %.4f, q_peak %.1f kPa, %ld steps\n", res.e0, q_peak / 1e3, res.shear_steps);
    } else {
      return usage();
    }
  } catch (const std::exception& e) {
    std::cerr << "demcal_packing_swap: " << e.what() << '\n';
    return 1;
  }
  return 0;
}
