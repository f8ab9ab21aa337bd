# Calibration layer (issue 4). So far: lab target curves. Objectives, parameter spaces and the
# NLopt/Ceres drivers are still to come.
add_library(demcal_calibrate lab_curve.cpp calibration.cpp density.cpp)
target_include_directories(demcal_calibrate PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(demcal_calibrate PUBLIC demcal_uq PRIVATE NLopt::nlopt Ceres::ceres GSL::gsl fmt::fmt tomlplusplus::tomlplusplus)
demcal_flags(demcal_calibrate)
