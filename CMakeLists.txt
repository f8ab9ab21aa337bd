cmake_minimum_required(VERSION 3.20)
project(demcal VERSION 0.1.0 LANGUAGES C CXX)  # C: FindHDF5 probes with a C compile

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(DEMCAL_WERROR "Treat warnings as errors on demcal targets" OFF)
option(DEMCAL_SANITIZE "Build with address and undefined-behaviour sanitizers" OFF)
option(DEMCAL_FUZZ "Build the libFuzzer target tests/demcal_libfuzzer (clang; scripts/fuzz.sh)" OFF)
option(DEMCAL_NATIVE "Tune for the build machine (-march=native); off keeps binaries portable" OFF)

# Every library from Debian packages; nothing vendored.
find_package(Eigen3 REQUIRED NO_MODULE)
# The system BLAS (libblas.so.3, Debian's alternative; OpenBLAS, which install-deps.sh installs),
# not ATLAS. Debian's Ceres was built against ATLAS: its link interface names ATLAS's libf77blas
# and libatlas, and its FindSuiteSparse's FindBLAS prefers ATLAS. Linked directly, ATLAS came
# before libblas.so.3 in symbol lookup, so OpenTURNS' and LAPACK's dgemm_ and friends were ATLAS's,
# whose sums follow the operands' alignment: a kriging fit of the same data gave other
# hyperparameters when the heap moved, and a calibration rerun on stored runs another posterior
# (tests/test_bayes.cpp, Emulator.AFitDoesNotDepend...). Ceres needs only the BLAS interface.
set(BLA_VENDOR Generic)
find_package(Ceres REQUIRED)
get_target_property(_ceres_links Ceres::ceres INTERFACE_LINK_LIBRARIES)
list(FILTER _ceres_links EXCLUDE REGEX "/lib(f77blas|atlas)\\.so$")
set_target_properties(Ceres::ceres PROPERTIES INTERFACE_LINK_LIBRARIES "${_ceres_links}")
find_package(NLopt REQUIRED)
find_package(GSL REQUIRED)
find_package(SQLite3 REQUIRED)
find_package(HDF5 REQUIRED COMPONENTS C CXX)
find_package(tomlplusplus REQUIRED)
find_package(CLI11 REQUIRED)
find_package(fmt REQUIRED)
find_package(Threads REQUIRED)
find_package(OpenMP REQUIRED)  # threads inside one run (engine/), deterministic for any count
# Studies over MPI (uq/mpi_dispatch.hpp): on when Open MPI is installed (scripts/install-deps.sh
# installs it), off with -DDEMCAL_MPI=OFF. Either build runs studies on its thread pool unless
# started by mpirun.
find_package(MPI COMPONENTS CXX)
option(DEMCAL_MPI "Build the MPI task dispatch (needs libopenmpi-dev)" ${MPI_CXX_FOUND})
if(DEMCAL_MPI AND NOT MPI_CXX_FOUND)
  message(FATAL_ERROR "DEMCAL_MPI=ON but no MPI found: apt-get install libopenmpi-dev openmpi-bin")
endif()
find_package(nlohmann_json REQUIRED)
find_package(OpenTURNS CONFIG REQUIRED)  # kriging, Metropolis-Hastings, Sobol indices (target OT)
find_package(PkgConfig REQUIRED)
pkg_check_modules(XXHASH REQUIRED IMPORTED_TARGET libxxhash)  # XXH3-128 for run keys

# Warnings and flags for our own targets only. -ffp-contract=off keeps results bit-identical
# whatever the compiler decides about fused multiply-adds.
function(demcal_flags target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -ffp-contract=off)
  if(DEMCAL_WERROR)
    target_compile_options(${target} PRIVATE -Werror)
  endif()
  if(DEMCAL_NATIVE)
    target_compile_options(${target} PRIVATE -march=native)
  endif()
  if(DEMCAL_FUZZ)  # coverage for libFuzzer in every library it reaches
    target_compile_options(${target} PRIVATE -fsanitize=fuzzer-no-link,address,undefined)
    target_link_options(${target} PRIVATE -fsanitize=address,undefined)
  endif()
  if(DEMCAL_SANITIZE)
    target_compile_options(${target} PRIVATE -fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer)
    target_link_options(${target} PRIVATE -fsanitize=address,undefined)
  endif()
endfunction()

add_subdirectory(records)
add_subdirectory(engine)
add_subdirectory(experiments)
add_subdirectory(uq)
add_subdirectory(database)
add_subdirectory(calibrate)
add_subdirectory(reports)
add_subdirectory(app)

if(CMAKE_PROJECT_NAME STREQUAL PROJECT_NAME)
  enable_testing()
  add_subdirectory(tests)
  add_subdirectory(bench)
endif()
