# The scenario launcher (docs/scenarios.md): scenario files, the processes of a run and their
# supervision, the summary from the run's logs; `flatfloor` is its thin main. Off the hardware
# path: nothing on the vehicle links it.
find_package(nlohmann_json 3 REQUIRED)
flatfloor_library(flatfloor_launcher
  SOURCES
    launcher.cpp
    process_group.cpp
    scenario.cpp
    scenario_files.cpp
    summary.cpp
  DEPS flatfloor_config flatfloor_link flatfloor_log flatfloor_mainframe flatfloor_onboard
       flatfloor_plant_settings flatfloor_can_udp)
target_link_libraries(flatfloor_launcher PRIVATE fmt::fmt nlohmann_json::nlohmann_json)

# `flatfloor ace`: an ACE plan (calib/) as a command sequence, and the ACE log from the run.
flatfloor_library(flatfloor_ace SOURCES ace.cpp DEPS flatfloor_calib flatfloor_onboard flatfloor_log)
target_link_libraries(flatfloor_ace PRIVATE fmt::fmt)

flatfloor_executable(flatfloor SOURCES main.cpp
  DEPS flatfloor_launcher flatfloor_ace CLI11::CLI11 fmt::fmt)
# The plot tool is the source tree's: the launcher runs it with python3 from there.
target_compile_definitions(flatfloor PRIVATE
  FLATFLOOR_PLOT_TOOL="${PROJECT_SOURCE_DIR}/tools/plot_run.py")
