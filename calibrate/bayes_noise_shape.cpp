// How the packing noise varies over the box (BayesOptions::noise_varies): the replicates measure S
// at the centre only, so its change elsewhere is read from the design runs themselves. Each
// emulator's leave-one-out residual z_i, standardised by the noise the emulator assumes there, has
// z_i^2 ~ (g(u_i) / g_assumed(u_i)) chi^2_1 when the noise at u_i is g(u_i) S and the emulator's own
// error is small against it, so log of that ratio = alpha + beta . (u - 0.5) is fit by maximum
// likelihood (a gamma regression with a log link, convex), pooled over the summaries, with NLopt.
// beta is the shape kept (S stays the replicates' at the centre, where g = 1). Where the emulator's
// own error is not small the ratio is pulled towards 1; repeating the fit on emulators rebuilt with
// the shape found was measured and covered worse (docs/validation/calibration-coverage.md).
#include "bayes_parts.hpp"

#include <nlopt.hpp>

#include <cmath>

namespace demcal::bayes_parts {

NoiseShape fit_noise_shape(const std::vector<GaussianProcess>& emulators, size_t dimension) {
  std::vector<std::vector<double>> x;  // u - 0.5 of each design run
  std::vector<double> z2;              // its squared standardised residual, one per summary
  for (const GaussianProcess& gp : emulators) {
    const std::vector<double> z = gp.leave_one_out_z();
    const std::vector<std::vector<double>> inputs = gp.inputs();
    // The last point is the replicates' mean at the centre (fit_emulators), whose noise is S / R.
    for (size_t i = 0; i + 1 < z.size(); ++i) {
      std::vector<double> xi(dimension);
      for (size_t k = 0; k < dimension; ++k) xi[k] = inputs[i][k] - 0.5;
      x.push_back(xi);
      z2.push_back(z[i] * z[i]);
    }
  }
  NoiseShape shape;
  shape.slope.assign(dimension, 0.0);
  if (z2.size() < 2 * (dimension + 1)) return shape;
  struct Data {
    const std::vector<std::vector<double>>& x;
    const std::vector<double>& z2;
  } data{x, z2};
  // Negative log likelihood of z2_i ~ g_i chi^2_1, up to constants: 0.5 sum (eta_i + z2_i e^-eta_i).
  auto objective = [](const std::vector<double>& w, std::vector<double>& grad, void* d) -> double {
    const Data& D = *static_cast<const Data*>(d);
    double f = 0;
    if (!grad.empty()) std::fill(grad.begin(), grad.end(), 0.0);
    for (size_t i = 0; i < D.z2.size(); ++i) {
      double eta = w[0];
      for (size_t k = 0; k < D.x[i].size(); ++k) eta += w[k + 1] * D.x[i][k];
      const double e = D.z2[i] * std::exp(-eta);
      f += 0.5 * (eta + e);
      if (!grad.empty()) {
        grad[0] += 0.5 * (1 - e);
        for (size_t k = 0; k < D.x[i].size(); ++k) grad[k + 1] += 0.5 * (1 - e) * D.x[i][k];
      }
    }
    return f;
  };
  nlopt::opt opt(nlopt::LD_LBFGS, static_cast<unsigned>(dimension + 1));
  opt.set_min_objective(objective, &data);
  // A noise that changes by more than e^4 (about 55 times in variance) across the box is not
  // what a packing does; the bound keeps a few outlying residuals from running away with it.
  opt.set_lower_bounds(std::vector<double>(dimension + 1, -4.0));
  opt.set_upper_bounds(std::vector<double>(dimension + 1, 4.0));
  opt.set_xtol_abs(1e-6);
  opt.set_maxeval(500);
  std::vector<double> w(dimension + 1, 0.0);
  double f = 0;
  try {
    opt.optimize(w, f);
  } catch (const std::exception&) {
    return shape;  // no slope rather than a wrong one
  }
  for (size_t k = 0; k < dimension; ++k) shape.slope[k] = w[k + 1];
  return shape;
}

}  // namespace demcal::bayes_parts
