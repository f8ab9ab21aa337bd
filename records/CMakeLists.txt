# The records of runs at the bottom of the layers: a run's curve rows, scalars and status, the shear
# box's rows and metrics, and the atomic file writes. Every other folder may use it; it uses none.
add_library(demcal_records run_status.cpp run_files.cpp shear_box_records.cpp)
target_include_directories(demcal_records PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(demcal_records PRIVATE fmt::fmt)
demcal_flags(demcal_records)
