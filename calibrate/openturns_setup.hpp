#pragma once
// OpenTURNS parallelises with TBB (parallel_reduce: the summation order follows the machine's load)
// and calls OpenBLAS, whose threaded kernels split work by thread count: either can change the last
// bits of a kriging fit, and an MCMC chain amplifies them. Results must not depend on the machine's
// load or core count, so every entry point of the Bayesian path calls this first: one TBB thread in
// OpenTURNS, one OpenBLAS thread, and OpenTURNS' warnings off. Idempotent.
namespace demcal {

void use_openturns_deterministically();

}  // namespace demcal
