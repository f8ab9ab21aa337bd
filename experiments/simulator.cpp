#include "simulator.hpp"

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>
#include <xxhash.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <mutex>
#include <nlohmann/json.hpp>
#include <sstream>
#include <thread>
#include <toml++/toml.h>

#include "numeric_csv.hpp"
#include "vec3.hpp"

extern char** environ;

namespace demcal {

namespace fs = std::filesystem;

namespace {

std::string shell_quote(const std::string& s) {
  std::string out = "'";
  for (char c : s) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}

std::string read_file(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// The last lines of a command's output, for a failed run's reason.
std::string tail_lines(const std::string& text, int count) {
  std::vector<std::string> lines;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);)
    if (line.find_first_not_of(" \t\r") != std::string::npos) lines.push_back(line);
  std::string out;
  for (size_t k = lines.size() > static_cast<size_t>(count) ? lines.size() - count : 0; k < lines.size(); ++k)
    out += (out.empty() ? "" : " | ") + lines[k];
  if (out.size() > 800) out = "..." + out.substr(out.size() - 800);
  return out.empty() ? "(no output on stderr)" : out;
}

struct CommandRun {
  int exit_status = -1;  // the command's exit status; -1 when it did not exit by itself
  bool timed_out = false;
  std::string out, err;
};

// Runs `sh -c "cd folder && command"` in its own process group with stdout and stderr into
// files in log_dir; past timeout_s the whole group is killed.
CommandRun run_command(const std::string& command, const std::string& folder, const fs::path& log_dir, double timeout_s) {
  const fs::path out_path = log_dir / "stdout.txt", err_path = log_dir / "stderr.txt";
  const std::string script = "cd " + shell_quote(folder) + " && " + command;
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, 0, "/dev/null", O_RDONLY, 0);
  posix_spawn_file_actions_addopen(&actions, 1, out_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_addopen(&actions, 2, err_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawnattr_t attr;
  posix_spawnattr_init(&attr);
  posix_spawnattr_setflags(&attr, POSIX_SPAWN_SETPGROUP);
  posix_spawnattr_setpgroup(&attr, 0);
  const char* argv[] = {"/bin/sh", "-c", script.c_str(), nullptr};
  pid_t pid = 0;
  const int spawned = posix_spawn(&pid, "/bin/sh", &actions, &attr, const_cast<char* const*>(argv), environ);
  posix_spawn_file_actions_destroy(&actions);
  posix_spawnattr_destroy(&attr);
  CommandRun r;
  if (spawned != 0) {
    r.err = std::string("cannot start /bin/sh: ") + std::strerror(spawned);
    return r;
  }
  const auto start = std::chrono::steady_clock::now();
  int status = 0;
  for (auto wait = std::chrono::milliseconds(2);; wait = std::min(wait * 2, std::chrono::milliseconds(100))) {
    const pid_t done = waitpid(pid, &status, WNOHANG);
    if (done == pid) break;
    if (std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count() > timeout_s) {
      kill(-pid, SIGKILL);
      waitpid(pid, &status, 0);
      r.timed_out = true;
      break;
    }
    std::this_thread::sleep_for(wait);
  }
  if (!r.timed_out && WIFEXITED(status)) r.exit_status = WEXITSTATUS(status);
  r.out = read_file(out_path), r.err = read_file(err_path);
  return r;
}

fs::path fresh_folder(const std::string& stem) {
  static std::atomic<unsigned long> counter{0};
  const fs::path p = fs::temp_directory_path() /
                     (stem + "-" + std::to_string(static_cast<long>(getpid())) + "-" + std::to_string(counter.fetch_add(1)));
  fs::create_directories(p);
  return p;
}

std::atomic<bool> commands_allowed{true};

// The engine's version: the first line its version command prints, once per command and folder.
std::string engine_version(const SimulatorSpec& s) {
  if (!commands_allowed) return "not asked (commands are not allowed in this process)";
  std::string command = s.version_command;
  if (command.empty()) command = s.command.substr(0, s.command.find_first_of(" \t")) + " --version";
  static std::mutex guard;
  static std::map<std::string, std::string> known;
  const std::string key = s.folder + "\n" + command;
  {
    const std::lock_guard<std::mutex> lock(guard);
    if (const auto it = known.find(key); it != known.end()) return it->second;
  }
  const fs::path logs = fresh_folder("demcal-version");
  const CommandRun r = run_command(command, s.folder, logs, 60);
  fs::remove_all(logs);
  if (r.exit_status != 0)
    throw SpecError("[simulator] version_command \"" + command + "\": " +
                    (r.timed_out ? std::string("did not finish in 60 s") : "exited with status " + std::to_string(r.exit_status)) +
                    " (" + tail_lines(r.err, 3) + "); set simulator.version_command to a command that prints the engine's version");
  std::string line;
  for (const std::string& text : {r.out, r.err}) {
    std::istringstream in(text);
    while (line.find_first_not_of(" \t\r") == std::string::npos && std::getline(in, line)) {
    }
    if (line.find_first_not_of(" \t\r") != std::string::npos) break;
  }
  line.erase(line.find_last_not_of(" \t\r") + 1);
  const std::lock_guard<std::mutex> lock(guard);
  return known.emplace(key, line).first->second;
}

std::string file_hash(const fs::path& p) {
  const std::string text = read_file(p);
  char hex[17];
  std::snprintf(hex, sizeof hex, "%016llx", static_cast<unsigned long long>(XXH3_64bits(text.data(), text.size())));
  return hex;
}

std::string substitute(std::string text, const std::map<std::string, std::string>& values) {
  for (const auto& [name, value] : values)
    for (size_t at = text.find(name); at != std::string::npos; at = text.find(name, at + value.size()))
      text.replace(at, name.size(), value);
  return text;
}

}  // namespace

void allow_simulator_commands(bool allowed) { commands_allowed = allowed; }

std::string simulator_identity(const SimulatorSpec& s, const std::string& source) {
  std::string text = "\n# simulator engine version: " + engine_version(s) + "\n# simulator files (xxh3):";
  std::vector<std::string> names;
  std::istringstream words(s.command);
  for (std::string w; words >> w;) {
    if (w.find('{') != std::string::npos) continue;
    w.erase(0, w.find_first_not_of("'\""));
    w.erase(w.find_last_not_of("'\"") + 1);
    const fs::path p = fs::path(w).is_absolute() ? fs::path(w) : fs::path(s.folder) / w;
    if (!w.empty() && fs::is_regular_file(p)) names.push_back(w);
  }
  for (const std::string& f : s.files) {
    const fs::path p = fs::path(f).is_absolute() ? fs::path(f) : fs::path(s.folder) / f;
    if (!fs::is_regular_file(p)) throw SpecError(source + ": key 'simulator.files': no file " + p.string());
    names.push_back(f);
  }
  for (const std::string& n : names)
    text += " " + n + " " + file_hash(fs::path(n).is_absolute() ? fs::path(n) : fs::path(s.folder) / n) + ";";
  return text + "\n";
}

TriaxialResult run_external_triaxial(const TriaxialSpec& spec, uint64_t seed, const std::string& run_key, int threads) {
  const auto start = std::chrono::steady_clock::now();
  TriaxialResult res;
  res.particles = static_cast<size_t>(spec.particles);
  const SimulatorSpec& sim = spec.simulator;
  const fs::path dir = fresh_folder("demcal-run-" + run_key.substr(0, 12));
  auto finish = [&](Outcome outcome) {
    res.outcome = std::move(outcome);
    res.wall_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    if (res.ok()) fs::remove_all(dir);
    else res.outcome.reason += " (the run's folder: " + dir.string() + ")";
    return res;
  };
  {
    std::ofstream(dir / "spec.toml") << spec.canonical_toml;
    std::ofstream json(dir / "spec.json");
    json << toml::json_formatter{toml::parse(spec.canonical_toml)} << "\n";
    nlohmann::ordered_json run{{"seed", seed}, {"run_key", run_key}, {"spec_source", spec.source}, {"threads", threads}};
    std::ofstream(dir / "run.json") << run.dump(2) << "\n";
  }
  const std::string command = substitute(sim.command, {{"{spec}", shell_quote((dir / "spec.toml").string())},
                                                       {"{spec_json}", shell_quote((dir / "spec.json").string())},
                                                       {"{seed}", std::to_string(seed)},
                                                       {"{out}", shell_quote(dir.string())},
                                                       {"{key}", run_key},
                                                       {"{threads}", std::to_string(threads)}});
  const CommandRun r = run_command(command, sim.folder, dir, sim.timeout_s);
  if (r.timed_out) {
    std::ostringstream m;
    m << "the simulator ran past simulator.timeout_s = " << sim.timeout_s << " s and was killed: " << tail_lines(r.err, 5);
    return finish(Outcome::failed(m.str()));
  }
  if (r.exit_status != 0)
    return finish(Outcome::failed((r.exit_status < 0 ? std::string("the simulator was killed by a signal")
                                                     : "the simulator exited with status " + std::to_string(r.exit_status)) +
                                  ": " + tail_lines(r.err, 5)));
  std::vector<std::string> optional;
  for (const CurveColumnInfo& c : kCurveColumnInfo)
    if (c.member != &CurveRow::axial_strain && c.member != &CurveRow::q_pa && c.member != &CurveRow::volumetric_strain)
      optional.push_back(c.name);
  NumericCsv csv;
  try {
    csv = read_numeric_csv((dir / "curve.csv").string(), {"axial_strain", "q_pa", "volumetric_strain"}, optional, "simulator curve",
                           "expected a header of `demcal fields` curve columns, axial_strain, q_pa and volumetric_strain at least");
  } catch (const SpecError& e) {
    return finish(Outcome::failed(e.what()));
  }
  for (size_t k = 0; k < csv.rows.size(); ++k) {
    CurveRow row{};
    for (int c = 0; c < kCurveColumnCount; ++c) {
      const int at = csv.index(curve_column_name(c));
      curve_value(row, c) = at >= 0 ? csv.rows[k][at] : NAN;
    }
    // What the columns given determine: the lateral stress is the confining stress it is held at.
    if (std::isnan(row.sigma3_pa)) row.sigma3_pa = spec.confining_pa;
    if (std::isnan(row.sigma1_pa)) row.sigma1_pa = row.sigma3_pa + row.q_pa;
    if (std::isnan(row.p_pa)) row.p_pa = (row.sigma1_pa + 2.0 * row.sigma3_pa) / 3.0;
    if (std::isnan(row.phi_mob_deg))
      row.phi_mob_deg = std::asin((row.sigma1_pa - row.sigma3_pa) / (row.sigma1_pa + row.sigma3_pa)) * 180.0 / kPi;
    if (std::isnan(row.broken_bond_fraction)) row.broken_bond_fraction = 0;
    if (!std::isfinite(row.axial_strain) || !std::isfinite(row.q_pa) || !std::isfinite(row.volumetric_strain))
      return finish(Outcome::failed((dir / "curve.csv").string() + ":" + std::to_string(csv.line_numbers[k]) +
                                    ": axial_strain, q_pa and volumetric_strain must be finite numbers"));
    if (!res.curve.empty() && !(row.axial_strain > res.curve.back().axial_strain))
      return finish(Outcome::failed((dir / "curve.csv").string() + ":" + std::to_string(csv.line_numbers[k]) +
                                    ": axial_strain must increase from row to row"));
    res.curve.push_back(row);
  }
  res.e0 = res.curve.front().void_ratio;
  if (fs::exists(dir / "summary.json")) {
    try {
      const nlohmann::json j = nlohmann::json::parse(read_file(dir / "summary.json"));
      if (j.contains("e0") && j["e0"].is_number()) res.e0 = j["e0"].get<double>();
      if (j.contains("particles") && j["particles"].is_number_integer()) res.particles = j["particles"].get<size_t>();
      if (j.contains("spheres") && j["spheres"].is_number_integer()) res.spheres = j["spheres"].get<size_t>();
      if (j.contains("compression_steps") && j["compression_steps"].is_number()) res.compression_steps = j["compression_steps"].get<long>();
      if (j.contains("shear_steps") && j["shear_steps"].is_number()) res.shear_steps = j["shear_steps"].get<long>();
      if (j.contains("dt_s") && j["dt_s"].is_number()) res.dt_s = j["dt_s"].get<double>();
    } catch (const nlohmann::json::exception& e) {
      return finish(Outcome::failed((dir / "summary.json").string() + ": not valid JSON: " + e.what()));
    }
  }
  return finish(Outcome{});
}

TriaxialResult simulate_triaxial(const TriaxialSpec& spec, uint64_t seed, const std::string& run_key, const ProgressFn& progress,
                                 int threads_per_run, const ShearObserver& observer) {
  if (spec.simulator.enabled()) return run_external_triaxial(spec, seed, run_key, threads_per_run);
  return run_triaxial(spec, seed, progress, threads_per_run, observer);
}

}  // namespace demcal
