#include "openturns_setup.hpp"

#include <dlfcn.h>
#include <openturns/OT.hxx>
#include <openturns/TBB.hxx>  // not in OT.hxx

#include <cstdlib>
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

std::string blas_library() {
  void* f = dlsym(RTLD_DEFAULT, "dgemm_");
  Dl_info info;
  if (!f || !dladdr(f, &info) || !info.dli_fname) return "(no dgemm_ found)";
  char real[4096];
  return realpath(info.dli_fname, real) ? std::string(real) : std::string(info.dli_fname);
}

std::string blas_reproducibility_warning() {
  const std::string lib = blas_library();
  if (lib.find("atlas") == std::string::npos && lib.find("f77blas") == std::string::npos) return "";
  return "warning: the BLAS is ATLAS (" + lib + "), whose sums depend on where the heap puts their operands: " +
         "a rerun of this calibration may not retrace it. Install OpenBLAS (apt-get install libopenblas0-pthread) " +
         "or choose another libblas.so.3 with update-alternatives";
}

}  // namespace demcal
