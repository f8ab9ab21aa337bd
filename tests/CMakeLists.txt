find_package(GTest REQUIRED)
include(GoogleTest)

add_executable(demcal_tests test_contact.cpp test_dynamics.cpp test_protocol.cpp test_spec.cpp test_outputs.cpp test_study.cpp test_lab_curve.cpp test_calibration.cpp test_density.cpp test_rolling.cpp test_clump_shape.cpp test_rigid_rotation.cpp test_clumps.cpp test_bond.cpp test_asperities.cpp test_heap.cpp test_golden.cpp test_bayes.cpp test_hertz_mindlin.cpp test_parallel.cpp test_fouling.cpp test_materials.cpp test_fabric.cpp test_grain.cpp test_shear_box.cpp test_clump_library.cpp test_model_comparison.cpp test_condition_emulator.cpp test_pair_kernel.cpp)
target_link_libraries(demcal_tests PRIVATE demcal_uq demcal_database demcal_reports demcal_calibrate OT GSL::gsl PkgConfig::XXHASH SQLite::SQLite3 GTest::gtest_main)
target_compile_definitions(demcal_tests PRIVATE DEMCAL_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
demcal_flags(demcal_tests)
gtest_discover_tests(demcal_tests DISCOVERY_TIMEOUT 60)

add_test(NAME cli_bad_input COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli_bad_input.sh $<TARGET_FILE:demcal> ${PROJECT_SOURCE_DIR})
add_test(NAME kill_resume COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/kill_resume.sh $<TARGET_FILE:demcal>)
add_test(NAME cli_run COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli_run.sh $<TARGET_FILE:demcal> ${PROJECT_SOURCE_DIR})
add_test(NAME concurrent_db COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/concurrent_db.sh $<TARGET_FILE:demcal>)
add_test(NAME calibrate_resume COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/calibrate_resume.sh $<TARGET_FILE:demcal>)
add_test(NAME bayes_resume COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/bayes_resume.sh $<TARGET_FILE:demcal>)
add_test(NAME bayes_conditions COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/bayes_conditions.sh $<TARGET_FILE:demcal>)
add_test(NAME threads_identical COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/threads_identical.sh $<TARGET_FILE:demcal> ${PROJECT_SOURCE_DIR})
add_test(NAME batch_mode COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/batch_mode.sh $<TARGET_FILE:demcal>)
add_test(NAME predict COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/predict.sh $<TARGET_FILE:demcal>)
add_test(NAME shear_calibration COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/shear_calibration.sh $<TARGET_FILE:demcal>)
add_test(NAME sweep COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/sweep.sh $<TARGET_FILE:demcal> ${PROJECT_SOURCE_DIR})
add_test(NAME external_simulator COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/external_simulator.sh $<TARGET_FILE:demcal> ${PROJECT_SOURCE_DIR})

# Fuzzing the readers: the libFuzzer target's body, replayed with a fixed number of mutations of the
# seed corpus by a portable driver (scripts/fuzz.sh runs clang's libFuzzer on it for longer).
add_executable(demcal_fuzz fuzz/fuzz_parsers.cpp fuzz/fuzz_driver.cpp)
target_link_libraries(demcal_fuzz PRIVATE demcal_calibrate demcal_experiments)
target_compile_definitions(demcal_fuzz PRIVATE DEMCAL_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
demcal_flags(demcal_fuzz)
add_test(NAME fuzz_readers COMMAND demcal_fuzz ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/corpus 20000 1)
if(DEMCAL_FUZZ)  # clang only: the real coverage-guided libFuzzer (scripts/fuzz.sh)
  add_executable(demcal_libfuzzer fuzz/fuzz_parsers.cpp)
  target_link_libraries(demcal_libfuzzer PRIVATE demcal_calibrate demcal_experiments)
  target_compile_options(demcal_libfuzzer PRIVATE -fsanitize=fuzzer,address,undefined)
  target_link_options(demcal_libfuzzer PRIVATE -fsanitize=fuzzer,address,undefined)
endif()

# Simulation-based calibration of `demcal calibrate --method bayes` on an analytic stand-in
# (BAYES.md 3): coverage within the binomial band over 200 truths, and a negative control that must fail.
add_executable(demcal_sbc sbc_standin.cpp)
target_link_libraries(demcal_sbc PRIVATE demcal_calibrate OT GSL::gsl)
demcal_flags(demcal_sbc)
add_test(NAME sbc_coverage COMMAND demcal_sbc --truths 200)
add_test(NAME sbc_negative_control COMMAND demcal_sbc --truths 200 --negative-control)
add_test(NAME sbc_conditions COMMAND demcal_sbc --truths 200 --conditions)
# The longest tests (minutes each): scheduled first, so that the rest of the suite runs beside them.
set_tests_properties(sbc_coverage sbc_negative_control sbc_conditions PROPERTIES COST 1000)

# Studies over MPI (uq/mpi_dispatch.hpp), in builds with DEMCAL_MPI. The scripts add
# --oversubscribe, and --allow-run-as-root when run as root (CI).
if(DEMCAL_MPI)
  add_test(NAME mpi_study COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/mpi_study.sh $<TARGET_FILE:demcal> ${MPIEXEC_EXECUTABLE} ${MPIEXEC_PREFLAGS})
  add_test(NAME mpi_kill_resume COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/mpi_kill_resume.sh $<TARGET_FILE:demcal> ${MPIEXEC_EXECUTABLE} ${MPIEXEC_PREFLAGS})
  # One at a time: both oversubscribe the cores, and the kill test must find only its own ranks.
  set_tests_properties(mpi_study mpi_kill_resume PROPERTIES LABELS mpi RESOURCE_LOCK mpi)
endif()
# docs/reference/ is the binary's own `keys`, `fields` and `--help`: it fails when they drift apart.
add_test(NAME reference COMMAND ${PROJECT_SOURCE_DIR}/scripts/reference.sh $<TARGET_FILE:demcal> ${PROJECT_SOURCE_DIR} --check)
