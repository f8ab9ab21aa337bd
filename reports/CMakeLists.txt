add_library(demcal_reports report.cpp calibration_report.cpp heap_report.cpp bayes_report.cpp sweep_report.cpp fabric_report.cpp shear_box_report.cpp prediction_report.cpp model_comparison_report.cpp)
target_include_directories(demcal_reports PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(demcal_reports PUBLIC demcal_uq PRIVATE fmt::fmt tomlplusplus::tomlplusplus)
demcal_flags(demcal_reports)
