add_library(demcal_uq curve_metrics.cpp run_outputs.cpp statistics.cpp replication.cpp study.cpp)
target_include_directories(demcal_uq PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(demcal_uq PUBLIC demcal_experiments demcal_database Threads::Threads nlohmann_json::nlohmann_json PRIVATE Ceres::ceres GSL::gsl fmt::fmt)
demcal_flags(demcal_uq)
