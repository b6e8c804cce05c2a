flatfloor_library(flatfloor_mainframe
  SOURCES
    batch.cpp
    config.cpp
    csv_output.cpp
    svx.cpp
    svx_csv.cpp
    hand_controller.cpp
    omm.cpp
    omm_math.cpp
  DEPS flatfloor_config flatfloor_types Eigen3::Eigen)
target_link_libraries(flatfloor_mainframe PRIVATE fmt::fmt)
# OMM's report integrator must round after every operation as the FORTRAN did (docs/omm-svx.md).
set_source_files_properties(omm.cpp omm_math.cpp PROPERTIES COMPILE_OPTIONS -ffp-contract=off)

flatfloor_executable(flatfloor-mainframe SOURCES main.cpp DEPS flatfloor_mainframe CLI11::CLI11 fmt::fmt)
