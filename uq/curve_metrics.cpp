#include "curve_metrics.hpp"

#include <ceres/ceres.h>
#include <gsl/gsl_fit.h>

#include <cmath>

namespace demcal {

namespace {

// Residual of one curve point; parameters are log E0 and log q_ult so both stay positive.
struct HyperbolicResidual {
  double eps, q;
  template <typename T>
  bool operator()(const T* const x, T* residual) const {
    T e0 = exp(x[0]), qult = exp(x[1]);
    residual[0] = T(q) - T(eps) / (T(1.0) / e0 + T(eps) / qult);
    return true;
  }
};

}  // namespace

HyperbolicFit fit_hyperbolic(const std::vector<double>& eps, const std::vector<double>& q) {
  HyperbolicFit fit;
  double qmax = 0;
  for (double v : q) qmax = std::max(qmax, v);
  if (eps.size() < 3 || !(qmax > 0)) {
    fit.message = "too few points or no positive deviator stress";
    return fit;
  }
  // Starting point from the linearised hyperbola on points clear of zero.
  std::vector<double> x, y;
  for (size_t i = 0; i < eps.size(); ++i)
    if (eps[i] > 0 && q[i] > 0.05 * qmax) x.push_back(eps[i]), y.push_back(eps[i] / q[i]);
  double e0_start = NAN, qult_start = qmax;
  if (x.size() >= 2) {
    double c0, c1, cov00, cov01, cov11, sumsq;
    gsl_fit_linear(x.data(), 1, y.data(), 1, x.size(), &c0, &c1, &cov00, &cov01, &cov11, &sumsq);
    if (c0 > 0) e0_start = 1.0 / c0;
    if (c1 > 0) qult_start = 1.0 / c1;
  }
  if (!(e0_start > 0)) {
    for (size_t i = 0; i < eps.size(); ++i)
      if (eps[i] > 0 && q[i] > 0) { e0_start = 2.0 * q[i] / eps[i]; break; }
  }
  if (!(e0_start > 0)) {
    fit.message = "no point with positive strain and stress";
    return fit;
  }

  double p[2] = {std::log(e0_start), std::log(qult_start)};
  ceres::Problem problem;
  for (size_t i = 0; i < eps.size(); ++i)
    problem.AddResidualBlock(new ceres::AutoDiffCostFunction<HyperbolicResidual, 1, 2>(new HyperbolicResidual{eps[i], q[i]}),
                             nullptr, p);
  // Three decades either side of the start: a curve that softens after its peak drives E0 to
  // infinity (a rigid-plastic "hyperbola"), which must end as a failed fit, not as overflow.
  const double span = std::log(1e3), start[2] = {p[0], p[1]};
  for (int k = 0; k < 2; ++k) {
    problem.SetParameterLowerBound(p, k, start[k] - span);
    problem.SetParameterUpperBound(p, k, start[k] + span);
  }
  ceres::Solver::Options options;
  options.linear_solver_type = ceres::DENSE_QR;
  options.logging_type = ceres::SILENT;
  options.max_num_iterations = 200;
  options.function_tolerance = 1e-12;
  options.parameter_tolerance = 1e-12;
  options.num_threads = 1;
  ceres::Solver::Summary summary;
  ceres::Solve(options, &problem, &summary);
  if (summary.termination_type != ceres::CONVERGENCE) {
    fit.message = "Ceres did not converge: " + summary.message;
    return fit;
  }
  fit.E0_pa = std::exp(p[0]);
  fit.q_ult_pa = std::exp(p[1]);
  fit.rmse_pa = std::sqrt(2.0 * summary.final_cost / static_cast<double>(eps.size()));
  fit.ok = std::isfinite(fit.E0_pa) && std::isfinite(fit.q_ult_pa);
  if (!fit.ok) fit.message = "non-finite fit parameters";
  for (int k = 0; k < 2; ++k)
    if (fit.ok && std::abs(std::abs(p[k] - start[k]) - span) < 1e-6 * span) {
      fit.ok = false;
      fit.message = std::string(k == 0 ? "E0" : "q_ult") +
                    " ran to the fit's bound (1000 x its start): the curve is not hyperbolic (it softens after its peak)";
    }
  return fit;
}

CurveMetrics curve_metrics(const std::vector<CurveRow>& curve) {
  CurveMetrics m;
  if (curve.empty()) return m;
  size_t peak = 0;
  for (size_t i = 1; i < curve.size(); ++i)
    if (curve[i].q_pa > curve[peak].q_pa) peak = i;
  const CurveRow& pk = curve[peak];
  m.q_peak_pa = pk.q_pa;
  m.axial_strain_at_peak = pk.axial_strain;
  m.phi_peak_deg = pk.phi_mob_deg;
  const double half = 0.5 * m.q_peak_pa;
  for (size_t i = 1; i <= peak; ++i) {
    if (curve[i].q_pa >= half) {
      const CurveRow& a = curve[i - 1];
      const CurveRow& b = curve[i];
      const double t = (b.q_pa > a.q_pa) ? (half - a.q_pa) / (b.q_pa - a.q_pa) : 1.0;
      const double eps50 = a.axial_strain + t * (b.axial_strain - a.axial_strain);
      if (eps50 > 0) m.E50_pa = half / eps50;
      break;
    }
  }
  std::vector<double> eps, q;
  for (const CurveRow& r : curve) eps.push_back(r.axial_strain), q.push_back(r.q_pa);
  m.fit = fit_hyperbolic(eps, q);
  return m;
}

}  // namespace demcal
