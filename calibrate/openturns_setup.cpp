#include "openturns_setup.hpp"

#include <dlfcn.h>
#include <openturns/OT.hxx>
#include <openturns/TBB.hxx>  // not in OT.hxx

#include <mutex>

namespace demcal {

void use_openturns_deterministically() {
  static std::once_flag once;
  std::call_once(once, [] {
    OT::TBB::SetThreadsNumber(1);
    OT::Log::Show(OT::Log::NONE);  // e.g. "For coherency we set scale upper bounds": not the user's business
    // OpenBLAS is present when it is the system's BLAS (Debian's alternatives); its threads are set
    // through its own call, which the reference BLAS does not have.
    using SetThreads = void (*)(int);
    if (auto f = reinterpret_cast<SetThreads>(dlsym(RTLD_DEFAULT, "openblas_set_num_threads"))) f(1);
  });
}

}  // namespace demcal
