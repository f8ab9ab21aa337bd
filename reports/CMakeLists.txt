# Report layer (issue 3: markdown/CSV/plot reports). No sources yet; see calibrate/CMakeLists.txt.
add_library(demcal_reports INTERFACE)
target_link_libraries(demcal_reports INTERFACE demcal_uq fmt::fmt)
