#pragma once
// The summary quantities a Bayesian calibration matches (BAYES.md 4.1), computed the same way from
// a lab curve and from a simulated curve read at the lab's strain points: log q_peak, log E50 (the
// secant modulus q_peak/2 over the axial strain where q first reaches it, along straight lines from
// the origin through the points) and, when the curve has them, eps_v and the broken-bond fraction at
// the last point (what identifies a bond strength).
// Logs, so that a packing's relative scatter is one noise level over the whole box.
#include <cstdint>
#include <string>
#include <vector>

namespace demcal {

std::vector<std::string> curve_summary_names(bool with_volumetric_strain, bool with_broken_bonds = false);
// A direct shear curve (shear stress and vertical displacement against shear displacement) has the
// same three summaries under its own names: log tau_peak, log K50 (the secant shear stiffness at
// half the peak, Pa/m) and dz_end (the vertical displacement at the last point, m, dilation positive).
std::vector<std::string> shear_summary_names(bool with_vertical_displacement);
// NaN entries when the curve has no positive peak. Empty optional columns are left out.
std::vector<double> curve_summaries(const std::vector<double>& axial_strain, const std::vector<double>& q_pa,
                                    const std::vector<double>& volumetric_strain,
                                    const std::vector<double>& broken_bond_fraction = {});

// A target that is the mean curve of n tests peaks lower than its tests do (they peak at different
// strains), so its summaries are not the mean of theirs. The offset, per summary: the mean over
// `subsets` random n-subsets of `curves` (q on the target's strains, each one run) of the summaries
// of the subset's mean curve, less the mean of the runs' own. Only log q_peak and log E50 (the first
// two) are not linear in the curve; the rest are 0. All zeros when n <= 1; n above the curves'
// count is an error. Deterministic for a given seed.
std::vector<double> mean_curve_offset(const std::vector<double>& axial_strain, const std::vector<std::vector<double>>& q_curves,
                                      int n, size_t summary_count, uint64_t seed, int subsets = 1000);

}  // namespace demcal
