#include "run_message.hpp"

#include <cstring>
#include <stdexcept>
#include <type_traits>

#include "physics_id.hpp"
#include "registry.hpp"
#include "simulator.hpp"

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
  void put(const Outcome& o) { put(static_cast<int32_t>(o.status)), put(o.reason); }
  void put(const std::vector<std::string>& lines) {
    put(static_cast<uint64_t>(lines.size()));
    for (const std::string& s : lines) put(s);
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
  bool flag() {
    const uint8_t b = get<uint8_t>();
    if (b > 1) throw std::runtime_error("run message: a flag byte of " + std::to_string(b));
    return b == 1;
  }
  Outcome outcome() {
    const int32_t status = get<int32_t>();
    if (status < static_cast<int32_t>(RunStatus::ok) || status > static_cast<int32_t>(RunStatus::bad_input))
      throw std::runtime_error("run message: unknown run status " + std::to_string(status));
    Outcome o;
    o.status = static_cast<RunStatus>(status);
    o.reason = text();
    return o;
  }
  // A count of items of at least `least_bytes` each: more than the message could hold is truncation.
  uint64_t count(size_t least_bytes) {
    const uint64_t n = get<uint64_t>();
    if (n > (bytes_.size() - at_) / least_bytes) throw std::runtime_error("run message: truncated");
    return n;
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

// Version 2 carries shear-box tasks and results, result version 3 a triaxial run's sphere count: a
// file of an older version (a batch plan of an older build) is refused by its magic rather than misread.
constexpr uint32_t kTaskMagic = 0x64637432;    // "dct2"
constexpr uint32_t kResultMagic = 0x64637233;  // "dcr3": TriaxialResult::spheres

void check_magic(Reader& r, uint32_t magic, const char* what) {
  if (r.get<uint32_t>() != magic) throw std::runtime_error(std::string("run message: not a ") + what);
}

}  // namespace

std::vector<char> encode_task(const WireTask& t) {
  Writer w;
  w.put(kTaskMagic);
  w.put(t.spec_toml), w.put(t.spec_source), w.put(t.seed), w.put(static_cast<int32_t>(t.threads_per_run));
  w.put(static_cast<uint8_t>(t.shear_box.has_value()));
  if (t.shear_box) w.put(*t.shear_box), w.put(t.command);
  return std::move(w.bytes);
}

WireTask decode_task(const std::vector<char>& bytes) {
  Reader r(bytes);
  check_magic(r, kTaskMagic, "task");
  WireTask t;
  t.spec_toml = r.text(), t.spec_source = r.text(), t.seed = r.get<uint64_t>(), t.threads_per_run = r.get<int32_t>();
  if (t.threads_per_run < 1) throw std::runtime_error("run message: " + std::to_string(t.threads_per_run) + " threads per run");
  if (r.flag()) t.shear_box = r.get<ShearBoxOptions>(), t.command = r.text();
  r.finish();
  return t;
}

// Every member of TriaxialResult, in declaration order. A new member must be added here and in
// decode_result; the size check below is the reminder.
static_assert(sizeof(TriaxialResult) == sizeof(Outcome) + sizeof(std::vector<CurveRow>) + 2 * sizeof(size_t) + sizeof(double) +
                                            3 * sizeof(long) + 4 * sizeof(double) + sizeof(size_t) + sizeof(double) +
                                            sizeof(std::vector<std::string>),
              "TriaxialResult changed: encode its new member in run_message.cpp");

// Every member of ShearBoxOptions and ShearBoxResult, likewise.
static_assert(sizeof(ShearBoxOptions) == 7 * sizeof(double), "ShearBoxOptions changed: check run_message.cpp");
static_assert(sizeof(ShearBoxResult) == sizeof(Outcome) + sizeof(std::vector<ShearRow>) + 2 * sizeof(size_t) + 3 * sizeof(double) +
                                            2 * sizeof(long) + 3 * sizeof(double) + sizeof(std::vector<std::string>),
              "ShearBoxResult changed: encode its new member in run_message.cpp");

std::vector<char> encode_result(const WireResult& x) {
  const TriaxialResult& r = x.result;
  Writer w;
  w.put(kResultMagic);
  w.put(x.error), w.put(x.physics_id);
  w.put(r.outcome);
  w.put(static_cast<uint64_t>(r.curve.size()));
  for (const CurveRow& row : r.curve) w.put(row);
  w.put(static_cast<uint64_t>(r.particles)), w.put(static_cast<uint64_t>(r.spheres)), w.put(r.e0), w.put(r.compression_steps), w.put(r.shear_steps),
      w.put(r.shear_neighbor_builds), w.put(r.dt_s), w.put(r.wall_seconds), w.put(r.shear_wall_seconds),
      w.put(r.inertial_number), w.put(static_cast<uint64_t>(r.fines)), w.put(r.vci);
  w.put(r.warnings);
  w.put(static_cast<uint8_t>(x.shear.has_value()));
  if (const auto& b = x.shear) {
    w.put(b->outcome);
    w.put(static_cast<uint64_t>(b->curve.size()));
    for (const ShearRow& row : b->curve) w.put(row);
    w.put(static_cast<uint64_t>(b->grains)), w.put(static_cast<uint64_t>(b->spheres)), w.put(b->height_m), w.put(b->e0),
        w.put(b->split_height_m), w.put(b->consolidation_steps), w.put(b->shear_steps), w.put(b->dt_s), w.put(b->wall_seconds),
        w.put(b->inertial_number);
    w.put(b->warnings);
  }
  return std::move(w.bytes);
}

namespace {
std::vector<std::string> read_lines(Reader& rd) {
  std::vector<std::string> lines(rd.count(sizeof(uint64_t)));
  for (std::string& s : lines) s = rd.text();
  return lines;
}
}  // namespace

WireResult decode_result(const std::vector<char>& bytes) {
  Reader rd(bytes);
  check_magic(rd, kResultMagic, "result");
  WireResult x;
  TriaxialResult& r = x.result;
  x.error = rd.text();
  x.physics_id = rd.text();
  r.outcome = rd.outcome();
  r.curve.resize(rd.count(sizeof(CurveRow)));
  for (CurveRow& row : r.curve) row = rd.get<CurveRow>();
  r.particles = rd.get<uint64_t>(), r.spheres = rd.get<uint64_t>(), r.e0 = rd.get<double>(), r.compression_steps = rd.get<long>(),
  r.shear_steps = rd.get<long>(), r.shear_neighbor_builds = rd.get<long>(), r.dt_s = rd.get<double>(),
  r.wall_seconds = rd.get<double>(), r.shear_wall_seconds = rd.get<double>(), r.inertial_number = rd.get<double>();
  r.fines = rd.get<uint64_t>(), r.vci = rd.get<double>();
  r.warnings = read_lines(rd);
  if (rd.flag()) {
    ShearBoxResult& b = x.shear.emplace();
    b.outcome = rd.outcome();
    b.curve.resize(rd.count(sizeof(ShearRow)));
    for (ShearRow& row : b.curve) row = rd.get<ShearRow>();
    b.grains = rd.get<uint64_t>(), b.spheres = rd.get<uint64_t>(), b.height_m = rd.get<double>(), b.e0 = rd.get<double>(),
    b.split_height_m = rd.get<double>(), b.consolidation_steps = rd.get<long>(), b.shear_steps = rd.get<long>(),
    b.dt_s = rd.get<double>(), b.wall_seconds = rd.get<double>(), b.inertial_number = rd.get<double>();
    b.warnings = read_lines(rd);
  }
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
    if (task.shear_box) x.shear = run_shear_box(spec, *task.shear_box, task.seed, {}, task.threads_per_run);
    else x.result = simulate_triaxial(spec, task.seed, run_key(task.spec_toml, task.seed, kPhysicsId), {}, task.threads_per_run);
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
