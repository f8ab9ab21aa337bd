add_library(demcal_experiments spec.cpp triaxial.cpp numeric_csv.cpp clump_template.cpp)
target_include_directories(demcal_experiments PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(demcal_experiments PUBLIC demcal_engine PRIVATE tomlplusplus::tomlplusplus)
demcal_flags(demcal_experiments)
