#include "study.hpp"

#include <nlohmann/json.hpp>

#include <fmt/format.h>

#include <algorithm>
#include <map>
#include <set>
#include <stdexcept>

namespace demcal {

namespace {
std::vector<std::string> study_quantities() {
  std::vector<std::string> out;
  for (const RunScalarField& f : kRunScalarFields)
    if (f.study) out.push_back(f.name);
  return out;
}
}  // namespace

const std::vector<std::string> kStudyQuantities = study_quantities();

std::string study_quantity_names() {
  std::string out;
  for (const std::string& q : kStudyQuantities) out += (out.empty() ? "" : ", ") + q;
  return out;
}

double scalar_value(const RunScalars& s, const std::string& q) {
  const RunScalarField* f = find_run_scalar(q);
  if (!f || !f->study) throw std::invalid_argument("unknown quantity '" + q + "' (expected one of " + study_quantity_names() + ")");
  return s.*f->member;
}

std::vector<QuantityStats> study_stats(const std::vector<StoredRun>& runs) {
  std::map<long, std::vector<const StoredRun*>> by_n;
  for (const StoredRun& r : runs) by_n[r.particles].push_back(&r);
  std::vector<QuantityStats> out;
  for (const auto& [n, group] : by_n)
    for (const std::string& q : kStudyQuantities) {
      std::vector<double> v;
      for (const StoredRun* r : group) v.push_back(r->outcome.ok() ? scalar_value(r->scalars, q) : NAN);
      out.push_back({n, q, sample_stats(v)});
    }
  return out;
}

std::string csv_number(double x) { return std::isfinite(x) ? fmt::format("{:.10g}", x) : ""; }
std::string csv_field(const std::string& s) {
  if (s.find_first_of(",\"\n") == std::string::npos) return s;
  std::string q = "\"";
  for (char c : s) q += (c == '"') ? std::string("\"\"") : std::string(1, c);
  return q + "\"";
}

namespace {
std::string num(double x) { return csv_number(x); }
}  // namespace

std::string run_csv_columns() {
  std::string t = "N,seed,run_key,status,";
  for (const RunScalarField& f : kRunScalarFields) t += std::string(f.name) + ",";
  return t + "fit_status";
}

std::string run_csv_row(const StoredRun& r) {
  std::string t = fmt::format("{},{},{},{},", r.particles, r.seed, r.key, csv_field(r.outcome.text()));
  for (const RunScalarField& f : kRunScalarFields) t += num(r.scalars.*f.member) + ",";
  return t + csv_field(r.scalars.fit_status);
}

std::string runs_csv(const std::vector<StoredRun>& runs) {
  std::string t = run_csv_columns() + "\n";
  for (const StoredRun& r : runs) t += run_csv_row(r) + "\n";
  return t;
}

std::string stats_csv(const std::vector<QuantityStats>& stats, bool with_n) {
  std::string t = with_n ? "N,quantity,n,mean,sd,halfwidth95,cov_ci,cov_classic\n" : "quantity,n,mean,sd,halfwidth95,cov_ci,cov_classic\n";
  for (const QuantityStats& q : stats) {
    const SampleStats& s = q.stats;
    if (with_n) t += fmt::format("{},", q.particles);
    t += fmt::format("{},{},{},{},{},{},{}\n", q.quantity, s.n, num(s.mean), num(s.sd), num(s.halfwidth95), num(s.cov_ci),
                     num(s.cov_classic));
  }
  return t;
}

CriticalSize critical_cell_size(const std::vector<QuantityStats>& stats, const std::vector<std::string>& quantities,
                                double threshold) {
  CriticalSize c;
  c.threshold = threshold;
  c.quantities = quantities;
  std::vector<long> sizes;
  for (const QuantityStats& q : stats)
    if (sizes.empty() || sizes.back() != q.particles) sizes.push_back(q.particles);
  auto covs_of = [&](const std::string& name) {
    scalar_value(RunScalars{}, name);  // rejects unknown names
    std::vector<double> v;
    for (long n : sizes) {
      double cov = NAN;
      for (const QuantityStats& q : stats)
        if (q.particles == n && q.quantity == name) cov = q.stats.cov_ci;
      v.push_back(cov);
    }
    return v;
  };
  std::vector<std::vector<double>> all;
  for (const std::string& name : quantities) {
    all.push_back(covs_of(name));
    c.per_quantity.push_back(critical_size(sizes, {all.back()}, threshold));
  }
  c.overall = critical_size(sizes, all, threshold);
  return c;
}

std::string critical_json(const CriticalSize& c) {
  auto opt = [](const std::optional<long>& v) { return v ? nlohmann::ordered_json(*v) : nlohmann::ordered_json(nullptr); };
  nlohmann::ordered_json per = nlohmann::ordered_json::object();
  for (size_t i = 0; i < c.quantities.size(); ++i) per[c.quantities[i]] = opt(c.per_quantity[i]);
  nlohmann::ordered_json j;
  j["threshold"] = c.threshold;
  j["measure"] = "cov_ci = t_0.975 S / sqrt(n) / mean";
  j["critical_N"] = per;
  j["overall"] = opt(c.overall);
  return j.dump(2) + "\n";
}

}  // namespace demcal
