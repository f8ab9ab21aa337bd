#include "fabric_recorder.hpp"

#include <cmath>

namespace demcal {

ShearObserver FabricRecorder::observer() {
  return [this](const Model& model, const State& state, const CurveRow& row) {
    if (!records_.empty() && row.axial_strain < next_) return;
    records_.push_back({row, measure_fabric(model, state, options_)});
    while (next_ <= row.axial_strain) next_ += step_;
  };
}

double fine_radius_threshold_m(const TriaxialSpec& spec) {
  const double coarse_r = 0.5 * spec.sizes.diameter_m;
  if (spec.fouling.enabled()) return std::sqrt(coarse_r * 0.5 * spec.fouling.fine_diameter_m(spec.sizes.diameter_m));
  if (spec.sizes.fine_mass_fraction > 0 && spec.sizes.fine_mass_fraction < 1 && spec.shape == "sphere")
    return std::sqrt(coarse_r * 0.5 * spec.sizes.fine_diameter_m);
  return 0.0;
}

}  // namespace demcal
