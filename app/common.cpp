// What the commands share: progress lines, exit statuses, the run database beside a folder.
#include "commands.hpp"

#include <fmt/format.h>
#include <unistd.h>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <memory>

#include "density.hpp"
#include "physics_id.hpp"
#include "registry.hpp"
#include "spec.hpp"

namespace fs = std::filesystem;

namespace demcal::cli {

// Progress on a terminal only: one line rewritten in place, at most a few times a second, written
// by `line` (without its newline); none in CI or under a pipe.
ProgressFn throttled_progress(std::function<void(const Progress&)> line) {
  if (!isatty(fileno(stderr))) return {};
  auto last = std::make_shared<std::chrono::steady_clock::time_point>();
  return [last, line](const Progress& p) {
    auto now = std::chrono::steady_clock::now();
    if (now - *last < std::chrono::milliseconds(250)) return;
    *last = now;
    std::fprintf(stderr, "\r\033[K");
    line(p);
    std::fflush(stderr);
  };
}

ProgressFn terminal_progress() {
  return throttled_progress([](const Progress& p) {
    if (std::string(p.phase) != "shearing")
      std::fprintf(stderr, "%-11s step %9ld  unbalanced %.3g  %.3g steps/s", p.phase, p.step, p.unbalanced, p.steps_per_s);
    else
      std::fprintf(stderr, "%-11s step %9ld  eps_a %6.3f %%  q %9.1f Pa  %.3g steps/s  %4.0f s left", p.phase, p.step,
                   100.0 * p.axial_strain, p.q_pa, p.steps_per_s, p.seconds_left);
  });
}

// A database may hold runs of other physics: say so once, since none of them will be reused.
void note_stale_runs(Registry& registry) {
  const long stale = registry.stale_runs(kPhysicsId);
  if (stale > 0)
    std::fprintf(stderr, "note: %s holds %ld runs made by other physics than %s; they are kept but never reused (demcal db %s lists them)\n",
                 registry.path().c_str(), stale, kPhysicsId, registry.path().c_str());
}

// --threads-per-run 0 (the default of a single run): every core for a sample of at least
// kThreadedRunParticles spheres, one below it, where a step is too short to share
// (docs/validation/throughput.md, "Threads inside one run").
int engine_threads(int threads_per_run, long particles) {
  if (threads_per_run > 0) return threads_per_run;
  return particles >= kThreadedRunParticles ? resolve_threads(0) : 1;
}

// The commands that run a spec as given cannot take a relative-density target.
void refuse_relative_density(const TriaxialSpec& spec) {
  const std::string why = relative_density_refusal(spec);
  if (!why.empty()) throw SpecError(why);
}

std::string shell_quote(const std::string& s) {
  if (!s.empty() && s.find_first_not_of("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789_-./=:,@%+") ==
                        std::string::npos)
    return s;
  std::string q = "'";
  for (char c : s) q += (c == '\'') ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

std::string command_line(int argc, char** argv) {
  std::string c;
  for (int i = 0; i < argc; ++i) c += (i ? " " : "") + shell_quote(argv[i]);
  return c;
}

std::string default_db(const std::string& out_dir) {
  return (fs::absolute(out_dir).parent_path() / "demcal.sqlite").string();
}

// A point with triaxial.relative_density > 0: the compaction friction that gives it over these
// seeds (calibrate-density's search on the spec without the target, so that every Dr of one sample
// shares the e_min and e_max compressions), and the spec at that friction without the target.
// A search that fails ends the command as a failed run.
TriaxialSpec resolve_relative_density(const std::string& spec_path, std::vector<Override> overrides,
                                      const std::vector<uint64_t>& seeds, int threads, Registry& registry, SweepDensity& out) {
  out.relative_density = load_spec(spec_path, overrides).relative_density;
  overrides.push_back({"triaxial.relative_density", "0"});
  const TriaxialSpec base = load_spec(spec_path, overrides);
  const DensityResult r = target_density(base, {-1, out.relative_density}, seeds, threads, 0.1, &registry, kPhysicsId);
  if (!r.outcome.ok())
    throw RunFailure(fmt::format("{}: triaxial.relative_density = {}: {}", spec_path, out.relative_density, r.outcome.text()));
  out.e_min = r.e_min, out.e_max = r.e_max, out.e_reached = r.e_reached;
  out.target_void_ratio = r.target_void_ratio, out.phi_iso_deg = r.phi_iso_deg;
  out.compressions = r.compressions, out.reused = r.reused;
  overrides.push_back({"triaxial.compaction_friction_deg", fmt::format("{:.17g}", r.phi_iso_deg)});
  return load_spec(spec_path, overrides);
}

}  // namespace demcal::cli
