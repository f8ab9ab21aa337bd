#include "run_message.hpp"

#include <cstring>
#include <stdexcept>
#include <type_traits>

#include "physics_id.hpp"

namespace demcal {

namespace {

class Writer {
 public:
  template <class T>
  void put(const T& v) {
    static_assert(std::is_trivially_copyable_v<T>);
    const char* p = reinterpret_cast<const char*>(&v);
    bytes.insert(bytes.end(), p, p + sizeof v);
  }
  void put(const std::string& s) {
    put(static_cast<uint64_t>(s.size()));
    bytes.insert(bytes.end(), s.begin(), s.end());
  }
  std::vector<char> bytes;
};

class Reader {
 public:
  explicit Reader(const std::vector<char>& b) : bytes_(b) {}
  template <class T>
  T get() {
    static_assert(std::is_trivially_copyable_v<T>);
    need(sizeof(T));
    T v;
    std::memcpy(&v, bytes_.data() + at_, sizeof v);
    at_ += sizeof v;
    return v;
  }
  std::string text() {
    const uint64_t n = get<uint64_t>();
    need(n);
    std::string s(bytes_.data() + at_, n);
    at_ += n;
    return s;
  }
  void finish() const {
    if (at_ != bytes_.size()) throw std::runtime_error("run message: " + std::to_string(bytes_.size() - at_) + " bytes left over");
  }

 private:
  void need(uint64_t n) const {
    if (n > bytes_.size() - at_) throw std::runtime_error("run message: truncated");
  }
  const std::vector<char>& bytes_;
  size_t at_ = 0;
};

constexpr uint32_t kTaskMagic = 0x64637431;    // "dct1"
constexpr uint32_t kResultMagic = 0x64637231;  // "dcr1"

void check_magic(Reader& r, uint32_t magic, const char* what) {
  if (r.get<uint32_t>() != magic) throw std::runtime_error(std::string("run message: not a ") + what);
}

}  // namespace

std::vector<char> encode_task(const WireTask& t) {
  Writer w;
  w.put(kTaskMagic);
  w.put(t.spec_toml), w.put(t.spec_source), w.put(t.seed), w.put(static_cast<int32_t>(t.threads_per_run));
  return std::move(w.bytes);
}

WireTask decode_task(const std::vector<char>& bytes) {
  Reader r(bytes);
  check_magic(r, kTaskMagic, "task");
  WireTask t;
  t.spec_toml = r.text(), t.spec_source = r.text(), t.seed = r.get<uint64_t>(), t.threads_per_run = r.get<int32_t>();
  r.finish();
  return t;
}

// Every member of TriaxialResult, in declaration order. A new member must be added here and in
// decode_result; the size check below is the reminder.
static_assert(sizeof(TriaxialResult) == sizeof(Outcome) + sizeof(std::vector<CurveRow>) + sizeof(size_t) + sizeof(double) +
                                            3 * sizeof(long) + 4 * sizeof(double) + sizeof(size_t) + sizeof(double) +
                                            sizeof(std::vector<std::string>),
              "TriaxialResult changed: encode its new member in run_message.cpp");

std::vector<char> encode_result(const WireResult& x) {
  const TriaxialResult& r = x.result;
  Writer w;
  w.put(kResultMagic);
  w.put(x.error), w.put(x.physics_id);
  w.put(static_cast<int32_t>(r.outcome.status)), w.put(r.outcome.reason);
  w.put(static_cast<uint64_t>(r.curve.size()));
  for (const CurveRow& row : r.curve) w.put(row);
  w.put(static_cast<uint64_t>(r.particles)), w.put(r.e0), w.put(r.compression_steps), w.put(r.shear_steps),
      w.put(r.shear_neighbor_builds), w.put(r.dt_s), w.put(r.wall_seconds), w.put(r.shear_wall_seconds),
      w.put(r.inertial_number), w.put(static_cast<uint64_t>(r.fines)), w.put(r.vci);
  w.put(static_cast<uint64_t>(r.warnings.size()));
  for (const std::string& s : r.warnings) w.put(s);
  return std::move(w.bytes);
}

WireResult decode_result(const std::vector<char>& bytes) {
  Reader rd(bytes);
  check_magic(rd, kResultMagic, "result");
  WireResult x;
  TriaxialResult& r = x.result;
  x.error = rd.text();
  x.physics_id = rd.text();
  const int32_t status = rd.get<int32_t>();
  if (status < static_cast<int32_t>(RunStatus::ok) || status > static_cast<int32_t>(RunStatus::bad_input))
    throw std::runtime_error("run message: unknown run status " + std::to_string(status));
  r.outcome.status = static_cast<RunStatus>(status);
  r.outcome.reason = rd.text();
  const uint64_t rows = rd.get<uint64_t>();
  if (rows > bytes.size() / sizeof(CurveRow)) throw std::runtime_error("run message: truncated");
  r.curve.resize(rows);
  for (CurveRow& row : r.curve) row = rd.get<CurveRow>();
  r.particles = rd.get<uint64_t>(), r.e0 = rd.get<double>(), r.compression_steps = rd.get<long>(),
  r.shear_steps = rd.get<long>(), r.shear_neighbor_builds = rd.get<long>(), r.dt_s = rd.get<double>(),
  r.wall_seconds = rd.get<double>(), r.shear_wall_seconds = rd.get<double>(), r.inertial_number = rd.get<double>();
  r.fines = rd.get<uint64_t>(), r.vci = rd.get<double>();
  const uint64_t warnings = rd.get<uint64_t>();
  if (warnings > bytes.size()) throw std::runtime_error("run message: truncated");
  for (uint64_t k = 0; k < warnings; ++k) r.warnings.push_back(rd.text());
  rd.finish();
  return x;
}

WireResult run_wire_task(const WireTask& task) {
  WireResult x;
  x.physics_id = kPhysicsId;
  try {
    const TriaxialSpec spec = parse_spec(task.spec_toml, task.spec_source);
    if (spec.canonical_toml != task.spec_toml)
      throw std::runtime_error("the worker reads the spec " + task.spec_source +
                               " differently (a clump template file missing or changed on the worker's machine?)");
    x.result = run_triaxial(spec, task.seed, {}, task.threads_per_run);
  } catch (const std::exception& e) {
    x.error = e.what();
  } catch (...) {
    x.error = "unknown exception";
  }
  return x;
}

std::string unusable_result_reason(const WireResult& x, const std::string& physics_id) {
  if (!x.error.empty()) return x.error;
  if (x.physics_id != physics_id)
    return "simulated by a build of physics " + x.physics_id + ", not this build's " + physics_id +
           " (every node must run the same demcal build)";
  return {};
}

}  // namespace demcal
