#include "sweep.hpp"

#include <fmt/format.h>
#include <gsl/gsl_fit.h>

#include <cmath>
#include <map>

#include "study.hpp"

namespace demcal {

size_t sweep_point_count(const std::vector<SweepAxis>& axes) {
  size_t n = 1;
  for (const SweepAxis& a : axes) n *= a.values.size();
  return n;
}

std::vector<std::string> sweep_point_values(const std::vector<SweepAxis>& axes, size_t point) {
  std::vector<std::string> v;
  for (const SweepAxis& a : axes) {
    v.push_back(a.values[point % a.values.size()]);
    point /= a.values.size();
  }
  return v;
}

std::vector<std::pair<std::string, std::string>> sweep_point_settings(const std::vector<SweepAxis>& axes, size_t point) {
  std::vector<std::pair<std::string, std::string>> out;
  for (const SweepAxis& a : axes) {
    const size_t i = point % a.values.size();
    out.emplace_back(a.key, a.values[i]);
    for (const LinkedKey& l : a.linked) out.emplace_back(l.key, l.values[i]);
    point /= a.values.size();
  }
  return out;
}

size_t sweep_reference_point(const std::vector<SweepAxis>& axes, size_t point) {
  return point - point % axes.front().values.size();
}

std::vector<std::string> sweep_quantities() {
  std::vector<std::string> q = kStudyQuantities;
  q.push_back("vci");
  q.push_back("fines");
  return q;
}

namespace {
double value_of(const StoredRun& r, const std::string& quantity) {
  if (!r.outcome.ok()) return NAN;
  return r.scalars.*find_run_scalar(quantity)->member;
}
std::string num(double x) { return csv_number(x); }
std::string axis_header(const std::vector<SweepAxis>& axes) {
  std::string t;
  for (const auto& [key, value] : sweep_point_settings(axes, 0)) t += key + ",";
  return t;
}
std::string axis_values(const std::vector<SweepAxis>& axes, size_t point) {
  std::string t;
  for (const auto& [key, value] : sweep_point_settings(axes, point)) t += csv_field(value) + ",";
  return t;
}
}  // namespace

std::vector<SweepPointStats> sweep_stats(const std::vector<SweepAxis>& axes, const std::vector<SweepRun>& runs, bool paired) {
  const size_t points = sweep_point_count(axes);
  std::vector<std::vector<const StoredRun*>> by_point(points);
  std::vector<std::map<uint64_t, const StoredRun*>> by_seed(points);
  for (const SweepRun& r : runs) by_point[r.point].push_back(&r.run), by_seed[r.point][r.run.seed] = &r.run;
  std::vector<SweepPointStats> out;
  for (size_t p = 0; p < points; ++p)
    for (const std::string& q : sweep_quantities()) {
      SweepPointStats s;
      s.point = p, s.quantity = q;
      std::vector<double> v, ratio;
      for (const StoredRun* r : by_point[p]) v.push_back(value_of(*r, q));
      s.stats = sample_stats(v);
      if (paired) {
        const size_t ref = sweep_reference_point(axes, p);
        for (const auto& [seed, r] : by_seed[p]) {
          auto it = by_seed[ref].find(seed);
          if (it != by_seed[ref].end()) ratio.push_back(value_of(*r, q) / value_of(*it->second, q));
        }
        s.ratio = sample_stats(ratio);
      }
      out.push_back(s);
    }
  return out;
}

std::string sweep_points_csv(const std::vector<SweepAxis>& axes, const std::vector<SweepPointStats>& stats) {
  std::string t = "point," + axis_header(axes) +
                  "quantity,n,mean,sd,halfwidth95,cov_ci,ratio_n,ratio_mean,ratio_halfwidth95,ratio_lo95,ratio_hi95\n";
  for (const SweepPointStats& s : stats) {
    const SampleStats& a = s.stats;
    const SampleStats& r = s.ratio;
    t += fmt::format("{},{}{},{},{},{},{},{},{},{},{},{},{}\n", s.point, axis_values(axes, s.point), s.quantity, a.n, num(a.mean),
                     num(a.sd), num(a.halfwidth95), num(a.cov_ci), r.n, num(r.mean), num(r.halfwidth95),
                     num(r.mean - r.halfwidth95), num(r.mean + r.halfwidth95));
  }
  return t;
}

std::string sweep_runs_csv(const std::vector<SweepAxis>& axes, const std::vector<SweepRun>& runs) {
  std::string t = "point," + axis_header(axes) + run_csv_columns() + "\n";
  for (const SweepRun& sr : runs) t += fmt::format("{},{}{}\n", sr.point, axis_values(axes, sr.point), run_csv_row(sr.run));
  return t;
}

BilayerFit fit_bilayer(const std::vector<double>& vci, const std::vector<double>& ratio) {
  BilayerFit f;
  std::vector<double> x, y;
  for (size_t i = 0; i < vci.size() && i < ratio.size(); ++i)
    if (vci[i] > 0 && std::isfinite(vci[i]) && ratio[i] > 0 && std::isfinite(ratio[i]))
      x.push_back(vci[i]), y.push_back(1.0 / ratio[i] - 1.0);
  f.n = static_cast<int>(x.size());
  if (f.n < 2) {
    f.message = "fewer than two fouled runs with a finite ratio";
    return f;
  }
  double c = 0, cov = 0, sumsq = 0;
  gsl_fit_mul(x.data(), 1, y.data(), 1, x.size(), &c, &cov, &sumsq);
  f.rmse = std::sqrt(sumsq / f.n);
  const double half = student_t_quantile(0.95, f.n - 1) * std::sqrt(cov);
  if (!(1.0 + c > 0)) {
    f.message = fmt::format("model error: the ratios rise faster than Eq. 5 allows for any E_b+f (it bounds E_eq/E_b by "
                            "1/(1 - VCI); the fit needs 1 + c = {:.3g} <= 0)", 1.0 + c);
    return f;
  }
  f.saturated_ratio = 1.0 / (1.0 + c);
  f.ratio_lo = 1.0 / (1.0 + c + half);
  f.ratio_hi = 1.0 + c - half > 0 ? 1.0 / (1.0 + c - half) : INFINITY;
  f.ok = true;
  return f;
}

double bilayer_ratio(double vci, double saturated_ratio) { return 1.0 / (1.0 - vci * (1.0 - 1.0 / saturated_ratio)); }

}  // namespace demcal
