#pragma once
// Scalar results of one triaxial curve: peak, the hyperbolic fit (Kondner/Duncan), E50.
#include <cmath>
#include <string>
#include <vector>

#include "triaxial.hpp"

namespace demcal {

// q = eps / (1/E0 + eps/q_ult), least squares over the whole curve (Ceres), started from the
// linearised form eps/q = 1/E0 + eps/q_ult (GSL linear fit). ok=false when the fit fails; the
// values are then NaN and message says why.
struct HyperbolicFit {
  double E0_pa = NAN, q_ult_pa = NAN, rmse_pa = NAN;
  bool ok = false;
  std::string message;
};
HyperbolicFit fit_hyperbolic(const std::vector<double>& axial_strain, const std::vector<double>& q_pa);

struct CurveMetrics {
  double q_peak_pa = NAN, axial_strain_at_peak = NAN, phi_peak_deg = NAN, E50_pa = NAN;
  HyperbolicFit fit;
};
// sin(phi_peak) = (s1 - s3)/(s1 + s3) at peak q; E50 = (q_peak/2)/eps where q first reaches q_peak/2.
CurveMetrics curve_metrics(const std::vector<CurveRow>& curve);

}  // namespace demcal
