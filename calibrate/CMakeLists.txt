# Calibration layer (issue 4: objectives, parameter spaces, NLopt/Ceres drivers). It has no
# sources yet; the target exists so that the layering and the library lookups are in place.
add_library(demcal_calibrate INTERFACE)
target_link_libraries(demcal_calibrate INTERFACE demcal_uq NLopt::nlopt Ceres::ceres GSL::gsl Eigen3::Eigen)
