add_library(demcal_database run_h5.cpp registry.cpp)
target_include_directories(demcal_database PUBLIC ${CMAKE_CURRENT_SOURCE_DIR} PRIVATE ${HDF5_INCLUDE_DIRS})
target_link_libraries(demcal_database PUBLIC demcal_records PRIVATE ${HDF5_LIBRARIES} SQLite::SQLite3 PkgConfig::XXHASH)
demcal_flags(demcal_database)
