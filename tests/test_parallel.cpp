// What travels between MPI ranks (uq/run_message.hpp) and the engine's threads inside one run.
#include <gtest/gtest.h>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>

#include "batch.hpp"
#include "engine.hpp"
#include "physics_id.hpp"
#include "registry.hpp"
#include "replication.hpp"
#include "run_h5.hpp"
#include "run_outputs.hpp"
#include "run_message.hpp"
#include "shear_box.hpp"
#include "spec.hpp"
#include "triaxial.hpp"

using namespace demcal;

namespace {
const std::string kBallast = DEMCAL_SOURCE_DIR "/experiments/jimenez/clean_ballast.toml";

TriaxialSpec small_clumps() {
  return load_spec(kBallast, {{"sample.particles", "60"}, {"sample.shape", "\"clump\""},
                              {"sample.clump_template", "\"kumara_clump4\""}, {"triaxial.final_axial_strain", "0.01"},
                              {"triaxial.strain_rate_per_s", "0.05"}});
}

void expect_same_result(const TriaxialResult& a, const TriaxialResult& b) {
  EXPECT_EQ(a.outcome.status, b.outcome.status);
  EXPECT_EQ(a.outcome.reason, b.outcome.reason);
  ASSERT_EQ(a.curve.size(), b.curve.size());
  EXPECT_EQ(0, std::memcmp(a.curve.data(), b.curve.data(), a.curve.size() * sizeof(CurveRow)));
  EXPECT_EQ(a.particles, b.particles);
  EXPECT_EQ(a.spheres, b.spheres);
  EXPECT_EQ(std::memcmp(&a.e0, &b.e0, sizeof a.e0), 0);
  EXPECT_EQ(a.compression_steps, b.compression_steps);
  EXPECT_EQ(a.shear_steps, b.shear_steps);
  EXPECT_EQ(a.shear_neighbor_builds, b.shear_neighbor_builds);
  EXPECT_EQ(a.dt_s, b.dt_s);
  EXPECT_EQ(a.inertial_number, b.inertial_number);
  EXPECT_EQ(a.fines, b.fines);
  EXPECT_EQ(std::memcmp(&a.vci, &b.vci, sizeof a.vci), 0);  // NaN for a clean run: compared as bits
  EXPECT_EQ(a.warnings, b.warnings);
}

void expect_same_shear_result(const ShearBoxResult& a, const ShearBoxResult& b) {
  EXPECT_EQ(a.outcome.status, b.outcome.status);
  EXPECT_EQ(a.outcome.reason, b.outcome.reason);
  ASSERT_EQ(a.curve.size(), b.curve.size());
  EXPECT_EQ(0, std::memcmp(a.curve.data(), b.curve.data(), a.curve.size() * sizeof(ShearRow)));
  EXPECT_EQ(a.grains, b.grains);
  EXPECT_EQ(a.spheres, b.spheres);
  EXPECT_EQ(a.height_m, b.height_m);
  EXPECT_EQ(a.e0, b.e0);
  EXPECT_EQ(a.split_height_m, b.split_height_m);
  EXPECT_EQ(a.consolidation_steps, b.consolidation_steps);
  EXPECT_EQ(a.shear_steps, b.shear_steps);
  EXPECT_EQ(a.dt_s, b.dt_s);
  EXPECT_EQ(a.inertial_number, b.inertial_number);
  EXPECT_EQ(a.warnings, b.warnings);
}
}  // namespace

TEST(RunMessage, TaskRoundTrips) {
  const WireTask t{"[sample]\nparticles = 10\n", "some/spec.toml", 0xfedcba9876543210ull, 3, std::nullopt, ""};
  const WireTask u = decode_task(encode_task(t));
  EXPECT_EQ(u.spec_toml, t.spec_toml);
  EXPECT_EQ(u.spec_source, t.spec_source);
  EXPECT_EQ(u.seed, t.seed);
  EXPECT_EQ(u.threads_per_run, 3);
}

TEST(RunMessage, ResultRoundTripsBitForBit) {
  WireResult x;
  x.result = run_triaxial(small_clumps(), 4);
  ASSERT_TRUE(x.result.ok()) << x.result.outcome.text();
  x.result.warnings = {"first warning", ""};
  x.result.wall_seconds = 1.25, x.result.shear_wall_seconds = 0.5;
  x.result.fines = 4321, x.result.vci = 0.3;
  x.physics_id = "physics-7";
  const WireResult y = decode_result(encode_result(x));
  EXPECT_EQ(y.error, "");
  EXPECT_EQ(y.physics_id, "physics-7");
  expect_same_result(x.result, y.result);
  EXPECT_EQ(y.result.wall_seconds, 1.25);
  EXPECT_EQ(y.result.shear_wall_seconds, 0.5);

  WireResult failed;
  failed.result.outcome = Outcome::bad_input("sample: no room");
  failed.error = "worker: out of memory";
  const WireResult z = decode_result(encode_result(failed));
  EXPECT_EQ(z.result.outcome.status, RunStatus::bad_input);
  EXPECT_EQ(z.result.outcome.reason, "sample: no room");
  EXPECT_EQ(z.error, "worker: out of memory");
}

// A direct shear run travels as a triaxial one does: the box's options and command with the task,
// the shear curve bit for bit with the result; a worker runs it to the bits of the local run.
TEST(RunMessage, ShearBoxTaskAndResultRoundTrip) {
  const std::string box_spec = DEMCAL_SOURCE_DIR "/experiments/ngo/fouling_shear_box.toml";
  const std::vector<Override> small = {{"sample.particles", "200"}, {"triaxial.compaction_friction_deg", "10"}};
  const TriaxialSpec spec = load_spec(box_spec, small);
  const ShearBoxOptions options = load_shear_box_options(
      box_spec, {{"shear_box.length_m", "0.04"}, {"shear_box.width_m", "0.04"}, {"shear_box.final_shear_strain", "0.01"}});
  WireTask t{spec.canonical_toml, spec.source, 9, 2, options, "demcal shear-box x --seed 9"};
  const WireTask u = decode_task(encode_task(t));
  ASSERT_TRUE(u.shear_box.has_value());
  EXPECT_EQ(0, std::memcmp(&*u.shear_box, &options, sizeof options));
  EXPECT_EQ(u.command, t.command);
  EXPECT_FALSE(decode_task(encode_task(WireTask{"x", "y", 1, 1, std::nullopt, ""})).shear_box.has_value());

  const ShearBoxResult local = run_shear_box(spec, options, 9);
  ASSERT_TRUE(local.ok()) << local.outcome.text();
  ASSERT_GT(local.curve.size(), 2u);
  const WireResult remote = decode_result(encode_result(run_wire_task(u)));
  ASSERT_EQ(remote.error, "");
  ASSERT_TRUE(remote.shear.has_value());
  expect_same_shear_result(local, *remote.shear);
  EXPECT_EQ(&remote.outcome(), &remote.shear->outcome);

  WireResult failed;
  failed.shear.emplace().outcome = Outcome::bad_input("shear_box.length_m: too narrow");
  failed.shear->warnings = {"w1", ""};
  const WireResult z = decode_result(encode_result(failed));
  ASSERT_TRUE(z.shear.has_value());
  EXPECT_EQ(z.outcome().status, RunStatus::bad_input);
  EXPECT_EQ(z.outcome().reason, "shear_box.length_m: too narrow");
  EXPECT_EQ(z.shear->warnings, failed.shear->warnings);
}

// A batch plan carries a shear-box task as a study makes it: the shard runs the box, and ingest
// stores it under the key `demcal shear-box --db` gives it, with its command and shear curve.
TEST(RunMessage, ABatchPlanCarriesShearBoxTasks) {
  namespace fs = std::filesystem;
  const fs::path d = fs::temp_directory_path() / ("demcal_plan_shear_" + std::to_string(::getpid()));
  fs::remove_all(d);
  const std::string box_spec = DEMCAL_SOURCE_DIR "/experiments/ngo/fouling_shear_box.toml";
  const TriaxialSpec spec = load_spec(box_spec, {{"sample.particles", "200"}, {"triaxial.compaction_friction_deg", "10"}});
  const ShearBoxOptions options = load_shear_box_options(
      box_spec, {{"shear_box.length_m", "0.04"}, {"shear_box.width_m", "0.04"}, {"shear_box.final_shear_strain", "0.01"}});
  const ReplicaTask task{spec, 3, "box seed 3", options, "demcal shear-box " + box_spec + " --seed 3"};
  {
    Registry registry((d / "db.sqlite").string());
    ASSERT_EQ(write_plan((d / "plan").string(), {task}, registry, kPhysicsId, 1), 1u);
  }
  EXPECT_EQ(run_plan_shard((d / "plan").string(), 0, 1).ran, 1u);
  Registry registry((d / "db.sqlite").string());
  const IngestSummary s = ingest_plan((d / "plan").string(), registry, kPhysicsId);
  EXPECT_EQ(s.stored, 1u) << s.first_error;
  const auto run = registry.find_run(task_run_key(task, kPhysicsId));
  ASSERT_TRUE(run.has_value());
  EXPECT_NE(run->summary_json.find("\"protocol\": \"shear_box\""), std::string::npos) << run->summary_json;
  EXPECT_NE(run->summary_json.find(task.command), std::string::npos) << run->summary_json;
  const ShearBoxResult local = run_shear_box(spec, options, 3);
  const RunFile file = read_run_h5(registry.curve_path(run->key));
  const std::vector<ShearRow> stored = shear_rows(file.shear_box);
  ASSERT_EQ(stored.size(), local.curve.size());
  EXPECT_EQ(0, std::memcmp(stored.data(), local.curve.data(), stored.size() * sizeof(ShearRow)));
  EXPECT_EQ(write_plan((d / "plan").string(), {task}, registry, kPhysicsId, 1), 0u);  // stored: nothing left to plan
  fs::remove_all(d);
}

TEST(RunMessage, MalformedMessagesAreRefused) {
  std::vector<char> bytes = encode_result(WireResult{});
  EXPECT_THROW(decode_task(bytes), std::runtime_error);  // a result is not a task
  bytes.pop_back();
  EXPECT_THROW(decode_result(bytes), std::runtime_error);  // truncated
  bytes = encode_task(WireTask{"x", "y", 1, 1, std::nullopt, ""});
  bytes.push_back(0);
  EXPECT_THROW(decode_task(bytes), std::runtime_error);  // bytes left over
  EXPECT_THROW(decode_result({}), std::runtime_error);
  bytes = encode_task(WireTask{"x", "y", 1, 1, std::nullopt, ""});
  bytes.back() = 2;  // the shear flag is a byte of 0 or 1
  EXPECT_THROW(decode_task(bytes), std::runtime_error);
  EXPECT_THROW(decode_task(encode_task(WireTask{"x", "y", 1, 0, std::nullopt, ""})), std::runtime_error);  // 0 threads
}

// The fuzz corpus's run messages (tests/fuzz/corpus/wire_*, after the byte that picks the reader)
// must still decode, or the fuzzer would only ever mutate refusals once the format moves on.
TEST(RunMessage, TheFuzzCorpusMessagesDecode) {
  int tasks = 0, results = 0;
  for (const auto& entry : std::filesystem::directory_iterator(DEMCAL_SOURCE_DIR "/tests/fuzz/corpus")) {
    const std::string name = entry.path().filename().string();
    if (name.rfind("wire_", 0) != 0) continue;
    std::ifstream in(entry.path(), std::ios::binary);
    std::vector<char> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    ASSERT_FALSE(bytes.empty()) << name;
    EXPECT_EQ(bytes.front(), 'F') << name;
    bytes.erase(bytes.begin());
    if (name.rfind("wire_task", 0) == 0) {
      const WireTask t = decode_task(bytes);
      EXPECT_EQ(encode_task(t), bytes) << name;
      ++tasks;
    } else {
      const WireResult r = decode_result(bytes);
      EXPECT_EQ(encode_result(r), bytes) << name;
      ++results;
    }
  }
  EXPECT_EQ(tasks, 2);
  EXPECT_EQ(results, 2);
}

// A worker re-reads the spec from its canonical text (a clump template by name, resolved beside
// the spec) and runs it on its own threads: the same bits as the run on rank 0 would have.
TEST(RunMessage, WorkerRunEqualsTheLocalRun) {
  const TriaxialSpec spec = small_clumps();
  const TriaxialResult local = run_triaxial(spec, 7);
  const WireResult remote = run_wire_task({spec.canonical_toml, spec.source, 7, 2, std::nullopt, ""});
  ASSERT_EQ(remote.error, "");
  expect_same_result(local, remote.result);
}

// A result is stored only by a build of the physics that made it (nodes of a cluster may run other builds).
TEST(RunMessage, ResultsOfOtherPhysicsOrWithErrorsAreUnusable) {
  const TriaxialSpec spec = small_clumps();
  WireResult r = run_wire_task({spec.canonical_toml, spec.source, 7, 1, std::nullopt, ""});
  EXPECT_EQ(r.physics_id, kPhysicsId);
  EXPECT_EQ(unusable_result_reason(r, kPhysicsId), "");
  EXPECT_NE(unusable_result_reason(r, "physics-0").find("same demcal build"), std::string::npos);
  r.error = "worker: out of memory";
  EXPECT_EQ(unusable_result_reason(r, kPhysicsId), "worker: out of memory");
}

TEST(RunMessage, WorkerRefusesASpecItReadsDifferently) {
  const TriaxialSpec spec = small_clumps();
  std::string text = spec.canonical_toml;
  text += "# appended by hand\n";  // parses, but to another canonical text
  const WireResult r = run_wire_task({text, spec.source, 7, 1, std::nullopt, ""});
  EXPECT_NE(r.error.find("differently"), std::string::npos) << r.error;
}

// The threaded force stage's lists: the particles that rows of earlier blocks list are exactly the
// gathered ones, and every pair into a gathered particle is buffered in slot order.
TEST(EngineThreads, GatherListsMatchTheirDefinition) {
  const TriaxialSpec spec = load_spec(kBallast, {{"sample.particles", "400"}});
  Model model;
  State s = prepare_sample(spec, 2, model);
  for (int blocks : {2, 3, 5}) {
    build_gather_lists(s.neighbors, s.size(), blocks);
    const NeighborList& nl = s.neighbors;
    std::vector<int> block_of(s.size());
    for (int b = 0; b < blocks; ++b)
      for (size_t i = row_block_begin(s.size(), b, blocks); i < row_block_begin(s.size(), b + 1, blocks); ++i) block_of[i] = b;
    std::vector<char> expect_gathered(s.size(), 0);
    for (size_t i = 0; i < s.size(); ++i)
      for (uint32_t k = nl.row_start[i]; k < nl.row_start[i + 1]; ++k)
        if (block_of[nl.partner[k]] != block_of[i]) expect_gathered[nl.partner[k]] = 1;
    std::vector<uint32_t> expect;
    for (size_t j = 0; j < s.size(); ++j)
      if (expect_gathered[j]) expect.push_back(static_cast<uint32_t>(j));
    EXPECT_EQ(nl.gathered, expect) << blocks << " blocks";
    EXPECT_FALSE(expect.empty());
    for (size_t g = 0; g < nl.gathered.size(); ++g)
      for (uint32_t m = nl.incoming_start[g]; m < nl.incoming_start[g + 1]; ++m) {
        EXPECT_EQ(nl.partner[nl.incoming_pair[m]], nl.gathered[g]);
        EXPECT_EQ(nl.share_of_pair[nl.incoming_pair[m]], m);
        if (m > nl.incoming_start[g]) {
          EXPECT_LT(nl.incoming_pair[m - 1], nl.incoming_pair[m]);
        }
      }
    size_t buffered = 0;
    for (uint32_t m : nl.share_of_pair) buffered += m != NeighborList::kNoShare;
    EXPECT_EQ(buffered, nl.incoming_pair.size());
  }
}
