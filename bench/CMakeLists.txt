add_executable(demcal_bench bench_engine.cpp)
set_target_properties(demcal_bench PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
target_link_libraries(demcal_bench PRIVATE demcal_experiments PkgConfig::XXHASH)
target_compile_definitions(demcal_bench PRIVATE DEMCAL_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
demcal_flags(demcal_bench)

add_executable(demcal_e0_definitions e0_definitions.cpp)
set_target_properties(demcal_e0_definitions PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
target_link_libraries(demcal_e0_definitions PRIVATE demcal_reports demcal_uq demcal_database GSL::gsl)
demcal_flags(demcal_e0_definitions)

# Repeatability of the Bayesian calibration on a 9-summary analytic problem (docs/validation/determinism.md).
add_executable(demcal_bayes_determinism bayes/determinism.cpp)
set_target_properties(demcal_bayes_determinism PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
target_link_libraries(demcal_bayes_determinism PRIVATE demcal_calibrate OT)
demcal_flags(demcal_bayes_determinism)

# Packings swapped between demcal and YADE: is an engine difference made compacting or shearing?
add_executable(demcal_packing_swap packing_swap.cpp)
set_target_properties(demcal_packing_swap PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
target_link_libraries(demcal_packing_swap PRIVATE demcal_uq)
demcal_flags(demcal_packing_swap)
