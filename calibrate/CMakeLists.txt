# Calibration layer: lab target curves, the parameter space and objective, the NLopt stages, Ceres
# covariance, void-ratio targeting.
add_library(demcal_calibrate lab_curve.cpp calibration.cpp density.cpp)
target_include_directories(demcal_calibrate PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(demcal_calibrate PUBLIC demcal_uq PRIVATE NLopt::nlopt Ceres::ceres Eigen3::Eigen GSL::gsl fmt::fmt tomlplusplus::tomlplusplus)
demcal_flags(demcal_calibrate)
