flatfloor_library(flatfloor_mainframe
  SOURCES
    batch.cpp
    command_sequence.cpp
    config.cpp
    csv_input.cpp
    csv_output.cpp
    svx.cpp
    svx_csv.cpp
    hand_controller.cpp
    omm.cpp
    omm_math.cpp
  DEPS flatfloor_config flatfloor_log flatfloor_types Eigen3::Eigen)
target_link_libraries(flatfloor_mainframe PRIVATE fmt::fmt)
# OMM's report integrator must round after every operation as the FORTRAN did (docs/omm-svx.md).
set_source_files_properties(omm.cpp omm_math.cpp PROPERTIES COMPILE_OPTIONS -ffp-contract=off)

# The mainframe as a process on the link (`flatfloor-mainframe run`): session, clock (real time or
# lockstep), run log. PeriodicLoop and MonotonicClock come from flatfloor_cycle, the one
# major-cycle schedule of the project.
flatfloor_library(flatfloor_mainframe_run
  SOURCES
    run/flight.cpp
    run/link_end.cpp
    run/run_log.cpp
    run/runner.cpp
  DEPS flatfloor_mainframe flatfloor_link flatfloor_log flatfloor_lockstep flatfloor_cycle)
target_link_libraries(flatfloor_mainframe_run PRIVATE fmt::fmt)

flatfloor_executable(flatfloor-mainframe SOURCES main.cpp
  DEPS flatfloor_mainframe flatfloor_mainframe_run CLI11::CLI11 fmt::fmt)
