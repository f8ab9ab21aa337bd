#pragma once
// OpenTURNS parallelises with TBB (parallel_reduce: the summation order follows the machine's load)
// and calls OpenBLAS, whose threaded kernels split work by thread count: either can change the last
// bits of a kriging fit, and an MCMC chain amplifies them. Results must not depend on the machine's
// load or core count, so every entry point of the Bayesian path calls this first: one TBB thread in
// OpenTURNS, one OpenBLAS thread, and OpenTURNS' warnings off. Idempotent.
#include <string>

namespace demcal {

void use_openturns_deterministically();

// The file of the library whose dgemm_ this process calls (OpenTURNS' and LAPACK's BLAS), for the
// reports: results are reproducible only on a BLAS whose sums do not follow the operands' alignment.
std::string blas_library();
// A warning when that BLAS is ATLAS (its sums follow the alignment of the operands, so a rerun of
// the same calibration need not retrace it), else empty.
std::string blas_reproducibility_warning();

}  // namespace demcal
