// The build without MPI (DEMCAL_MPI=OFF): no workers ever; studies use the thread pool.
#include <stdexcept>

#include "mpi_dispatch.hpp"

namespace demcal {

MpiSession::MpiSession(int&, char**&) {}
MpiSession::~MpiSession() = default;
int serve_as_mpi_worker() { return 0; }
int mpi_workers() { return 0; }

struct MpiDispatch::Impl {};
MpiDispatch::MpiDispatch(std::vector<WireTask>) { throw std::logic_error("this demcal was built without MPI"); }
MpiDispatch::~MpiDispatch() = default;
MpiDispatch::Returned MpiDispatch::next(bool) { throw std::logic_error("this demcal was built without MPI"); }

}  // namespace demcal
