add_library(demcal_engine packing.cpp neighbor.cpp forces.cpp walls.cpp integrator.cpp step.cpp measure.cpp)
target_include_directories(demcal_engine PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
demcal_flags(demcal_engine)
