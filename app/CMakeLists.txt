add_executable(demcal main.cpp common.cpp run_commands.cpp study_commands.cpp calibrate_commands.cpp grain_commands.cpp calibrate_bayes.cpp calibrate_pooled.cpp)
# The executable sits at build/demcal: tests and scripts rely on that name and place.
set_target_properties(demcal PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
target_compile_definitions(demcal PRIVATE DEMCAL_VERSION="${PROJECT_VERSION}"
  DEMCAL_DEFAULT_SPEC="${PROJECT_SOURCE_DIR}/experiments/jimenez/clean_ballast.toml"
  DEMCAL_DEFAULT_SHEAR_BOX_SPEC="${PROJECT_SOURCE_DIR}/experiments/ngo/fouling_shear_box.toml"
  DEMCAL_DEFAULT_HEAP_SPEC="${PROJECT_SOURCE_DIR}/experiments/mcdowell/scaled_ballast.toml"
  DEMCAL_DEFAULT_CALIBRATION_SPEC="${PROJECT_SOURCE_DIR}/experiments/jimenez/dense_calibration.toml"
  DEMCAL_SHAPES_DIR="${PROJECT_SOURCE_DIR}/experiments/shapes")
target_link_libraries(demcal PRIVATE demcal_uq demcal_database demcal_calibrate demcal_reports OT CLI11::CLI11 fmt::fmt)
demcal_flags(demcal)
