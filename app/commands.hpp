#pragma once
// The commands of the demcal executable, one file per family (run_commands.cpp, study_commands.cpp,
// calibrate_commands.cpp, grain_commands.cpp), and what they share (common.cpp). main.cpp parses
// the flags into these options and calls one command, which returns the exit status: 0 done,
// 2 bad input (SpecError), 3 a run failed numerically (RunFailure), 1 anything else.
#include <cstdint>
#include <functional>
#include <stdexcept>
#include <string>
#include <vector>

#include "calibrate_bayes.hpp"
#include "registry.hpp"
#include "spec.hpp"
#include "sweep_report.hpp"
#include "triaxial.hpp"

namespace demcal::cli {

constexpr int kExitBadInput = 2;
constexpr int kExitRunFailed = 3;
// A study step that failed numerically (not the input's fault): exit 3 with its reason.
struct RunFailure : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// Progress on a terminal only: one line rewritten in place, at most a few times a second, written
// by `line` (without its newline); none in CI or under a pipe.
ProgressFn throttled_progress(std::function<void(const Progress&)> line);
ProgressFn terminal_progress();  // compression and shearing of a triaxial run
// A database may hold runs of other physics: say so once, since none of them will be reused.
void note_stale_runs(Registry& registry);
// --threads-per-run 0 (the default of a single run): every core for a sample of at least
// kThreadedRunParticles spheres, one below it, where a step is too short to share
// (docs/validation/throughput.md, "Threads inside one run").
constexpr long kThreadedRunParticles = 2000;
int engine_threads(int threads_per_run, long particles);
// The commands that run a spec as given cannot take a relative-density target.
void refuse_relative_density(const TriaxialSpec& spec);
std::string command_line(int argc, char** argv);  // as a shell would take it back
std::string default_db(const std::string& out_dir);  // demcal.sqlite in the output folder's parent
// A point with triaxial.relative_density > 0: the compaction friction that gives it over these
// seeds (calibrate-density's search on the spec without the target), and the spec at that friction
// without the target. A search that fails is a RunFailure.
TriaxialSpec resolve_relative_density(const std::string& spec_path, std::vector<Override> overrides,
                                      const std::vector<uint64_t>& seeds, int threads, Registry& registry, SweepDensity& out);

struct StudyOptions {
  std::string spec_path = DEMCAL_DEFAULT_SPEC;
  std::vector<std::string> sets;
  std::string out_dir;
  std::string db_path;   // default: demcal.sqlite in the output folder's parent
  int threads = 0;
  int threads_per_run = 1;
  int seeds = 0;
  uint64_t first_seed = 1;
  std::vector<long> sizes;
  double threshold = -1;
  std::vector<std::string> quantities;
  bool quiet = false;
  std::string plan_dir;  // batch mode: write the missing runs as a plan instead of simulating
};

struct SweepOptions {
  StudyOptions study;
  std::string key, key2;
  std::vector<std::string> values, values2;
  std::vector<std::string> with;  // KEY=v1,v2,...: moves with --key
  bool unpaired = false;
};

struct CalibrateOptions {
  std::string spec_path = DEMCAL_DEFAULT_CALIBRATION_SPEC;
  std::vector<std::string> params, targets, sets;
  int seeds = 0;                // 0: [calibration] seeds, else 3
  uint64_t first_seed = 1001;  // away from the seeds that study commands start at
  long budget = 0;              // 0: [calibration] budget, else 60
  double target_replicas = 0;   // 0: [calibration] target_replicas, else 1
  int threads = 0;
  int threads_per_run = 1;
  std::string db_path, out_dir = "out/calibrate";
  std::string method;         // empty: [calibration] method, else bayes
  int replicates = 0;         // bayes; 0: [calibration] replicates, else 20
  std::string batch;          // bayes --batch: a count or "workers"; empty: the method's default
  BayesCommandOptions bayes;  // --method bayes only
};

struct DensityOptions {
  std::string spec_path = DEMCAL_DEFAULT_SPEC;
  std::vector<std::string> sets;
  double void_ratio = -1, relative_density = -1;
  int seeds = 3;
  uint64_t first_seed = 1;
  int threads = 0;
  std::string db_path, out_dir = "out/density";
};

struct PredictOptions {
  std::string spec_path, posterior;
  std::vector<std::string> targets, sets;
  int runs = 10;
  uint64_t first_seed = 1001;
  int threads = 0, threads_per_run = 1;
  std::string db_path, out_dir = "out/predict";
};

struct GrainRequest {
  std::string out;
  double length_m = 0.0532, elongation = 0.7, flatness = 0.65, min_radius_fraction = 0.25;
  int faces = 14, spheres = 30;
  uint64_t seed = 1;
};

int db_command(const std::string& path);
int run_command(const std::string& spec_path, uint64_t seed, const std::vector<std::string>& sets, const std::string& out_dir,
                const std::string& db_path, int threads_per_run, double fabric_step, bool no_plot, bool quiet);
int report_command(const std::string& dir);
int heap_command(const std::string& spec_path, uint64_t seed, const std::vector<std::string>& sets, const std::string& out_dir,
                 bool plot, int threads_per_run);
int shear_box_command(const std::string& spec_path, uint64_t seed, const std::vector<std::string>& sets,
                      const std::string& out_dir, const std::string& db_path, bool plot, int threads_per_run);
int study_command(const std::string& kind, StudyOptions o, const std::string& command);
int sweep_command(SweepOptions so, const std::string& command);
int calibrate_command(const CalibrateOptions& o, const std::string& command);
int density_command(const DensityOptions& o);
int predict_command(const PredictOptions& o, const std::string& command);
int compare_models_command(const std::vector<std::string>& flags, const std::string& out_dir, const std::string& command);
int shape_command(const std::string& name, int orientations);
int make_grain_command(const GrainRequest& g);

}  // namespace demcal::cli
