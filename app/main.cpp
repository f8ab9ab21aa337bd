// demcal command line. Exit status: 0 done, 2 bad input (spec, flags, files), 3 the run failed
// numerically (its summary.json says why), 1 anything else.
#include <CLI/CLI.hpp>
#include <fmt/format.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <iostream>

#include "curve_metrics.hpp"
#include "run_h5.hpp"
#include "run_outputs.hpp"
#include "spec.hpp"
#include "triaxial.hpp"

namespace fs = std::filesystem;
using namespace demcal;

namespace {

constexpr int kExitBadInput = 2;
constexpr int kExitRunFailed = 3;

// Progress on a terminal only: one line rewritten in place, at most a few times a second.
ProgressFn terminal_progress() {
  if (!isatty(fileno(stderr))) return {};
  auto last = std::make_shared<std::chrono::steady_clock::time_point>();
  return [last](const Progress& p) {
    auto now = std::chrono::steady_clock::now();
    if (now - *last < std::chrono::milliseconds(250)) return;
    *last = now;
    if (std::string(p.phase) == "compression")
      std::fprintf(stderr, "\r\033[K%-11s step %9ld  unbalanced %.3g  %.3g steps/s", p.phase, p.step, p.unbalanced,
                   p.steps_per_s);
    else
      std::fprintf(stderr, "\r\033[K%-11s step %9ld  eps_a %6.3f %%  q %9.1f Pa  %.3g steps/s  %4.0f s left", p.phase,
                   p.step, 100.0 * p.axial_strain, p.q_pa, p.steps_per_s, p.seconds_left);
    std::fflush(stderr);
  };
}

int run_command(const std::string& spec_path, uint64_t seed, const std::vector<std::string>& sets, const std::string& out_dir) {
  std::vector<Override> overrides;
  for (const std::string& s : sets) overrides.push_back(parse_override(s));
  const TriaxialSpec spec = load_spec(spec_path, overrides);  // throws SpecError before anything runs
  std::error_code ec;
  fs::create_directories(out_dir, ec);
  if (ec) throw SpecError(out_dir + ": cannot create the output folder: " + ec.message());

  std::fprintf(stderr, "demcal %s: triaxial test, %ld particles, seed %llu, spec %s\n", DEMCAL_VERSION, spec.particles,
               static_cast<unsigned long long>(seed), spec_path.c_str());
  ProgressFn progress = terminal_progress();
  TriaxialResult result = run_triaxial(spec, seed, progress);
  if (progress) std::fprintf(stderr, "\r\033[K");
  for (const std::string& w : result.warnings) std::fprintf(stderr, "warning: %s\n", w.c_str());

  const CurveMetrics metrics = result.ok() ? curve_metrics(result.curve) : CurveMetrics{};
  const std::string summary = summary_json(result, metrics, seed);
  const fs::path dir(out_dir);
  fs::remove(dir / "curve.csv", ec);  // a failed rerun must not leave an older run's curve behind
  if (result.ok()) write_curve_csv((dir / "curve.csv").string(), result.curve);
  RunFile file{spec.canonical_toml, seed, result.status, summary, DEMCAL_VERSION, result.curve};
  write_run_h5((dir / "run.h5").string(), file);
  write_text_atomically((dir / "summary.json").string(), summary);

  if (!result.ok()) {
    std::fprintf(stderr, "status: %s\nsummary: %s\n", result.status.c_str(), (dir / "summary.json").c_str());
    return kExitRunFailed;
  }
  std::fprintf(stderr, "e0 %.4f  q_peak %.1f Pa at eps_a %.4f  phi_peak %.2f deg  E0 %.4g Pa  q_ult %.4g Pa  E50 %.4g Pa\n",
               result.e0, metrics.q_peak_pa, metrics.axial_strain_at_peak, metrics.phi_peak_deg, metrics.fit.E0_pa,
               metrics.fit.q_ult_pa, metrics.E50_pa);
  std::fprintf(stderr, "%ld steps (%ld compression, %ld shearing) in %.1f s, %.3g particle-steps/s\n",
               result.compression_steps + result.shear_steps, result.compression_steps, result.shear_steps,
               result.wall_seconds,
               static_cast<double>(result.particles) * (result.compression_steps + result.shear_steps) / result.wall_seconds);
  std::printf("curve: %s\nsummary: %s\nrun: %s\n", (dir / "curve.csv").c_str(), (dir / "summary.json").c_str(),
              (dir / "run.h5").c_str());
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"demcal: calibration and uncertainty workbench for DEM models of railway ballast"};
  app.set_version_flag("--version", DEMCAL_VERSION);
  app.require_subcommand(1);

  std::string spec_path = DEMCAL_DEFAULT_SPEC;
  uint64_t seed = 1;
  std::vector<std::string> sets;
  std::string out_dir = "out/run";
  CLI::App* run = app.add_subcommand("run", "run one triaxial test: curve.csv, summary.json, run.h5 in --out");
  run->add_option("spec", spec_path, "spec file (TOML); default: the Jimenez clean-ballast spec")->capture_default_str();
  run->add_option("--seed", seed, "random seed of the sample")->capture_default_str();
  run->add_option("--set", sets, "override a spec value, section.key=value (repeatable)");
  run->add_option("--out", out_dir, "output folder")->capture_default_str();

  app.add_subcommand("keys", "list every spec key with its type, default and range")->callback([] {
    std::cout << describe_spec_keys();
  });

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? 0 : kExitBadInput;
  }
  try {
    if (*run) return run_command(spec_path, seed, sets, out_dir);
  } catch (const SpecError& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return kExitBadInput;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 1;
  }
  return 0;
}
