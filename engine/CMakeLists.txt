add_library(demcal_engine packing.cpp neighbor.cpp forces.cpp pair_kernels.cpp walls.cpp integrator.cpp step.cpp measure.cpp clump_shape.cpp bonds.cpp contact_laws.cpp void_fill.cpp fabric.cpp grain_generator.cpp)
target_include_directories(demcal_engine PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(demcal_engine PRIVATE Eigen3::Eigen OpenMP::OpenMP_CXX)
demcal_flags(demcal_engine)
