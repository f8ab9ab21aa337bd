# Calibration layer: lab target curves, the parameter space and objective, the NLopt stages, Ceres
# covariance, void-ratio targeting; the Bayesian path (emulator, MCMC, Sobol indices, the
# calibrate-emulate-sample loop) on OpenTURNS.
add_library(demcal_calibrate lab_curve.cpp problem.cpp objective.cpp calibration.cpp density.cpp summaries.cpp emulator.cpp mcmc.cpp sobol.cpp bayes.cpp bayes_likelihood.cpp bayes_emulators.cpp bayes_posterior.cpp bayes_design.cpp bayes_noise_shape.cpp bayes_dem.cpp bayes_outputs.cpp prediction.cpp condition_emulator.cpp model_comparison.cpp openturns_setup.cpp)
target_include_directories(demcal_calibrate PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(demcal_calibrate PUBLIC demcal_uq Eigen3::Eigen PRIVATE OT ${CMAKE_DL_LIBS} NLopt::nlopt Ceres::ceres GSL::gsl fmt::fmt tomlplusplus::tomlplusplus)
demcal_flags(demcal_calibrate)
