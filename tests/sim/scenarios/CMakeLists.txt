# The launcher: scenario files, the summary on synthetic logs, and the processes' wiring against
# stand-in scripts (unit); whole scenarios with the real programs (label scenario; over vcan0 in
# the rig, label vcan).
foreach(part scenario summary launcher)
  flatfloor_test(test_${part} SOURCES test_${part}.cpp
                 DEPS flatfloor_launcher flatfloor_log GTest::gmock LABELS unit)
endforeach()
find_package(nlohmann_json 3 REQUIRED)
target_link_libraries(test_summary PRIVATE nlohmann_json::nlohmann_json flatfloor_crc32c)
# The log tests' records built by hand (a log.dropped stream no public writer call declares).
target_include_directories(test_summary PRIVATE ${PROJECT_SOURCE_DIR}/tests/log)
# The command line as a person types it.
flatfloor_test(test_cli SOURCES test_cli.cpp
               DEPS flatfloor_log nlohmann_json::nlohmann_json GTest::gmock LABELS unit)
add_dependencies(test_cli flatfloor)

# Whole runs need every program of the loop built beside the launcher.
set(loop_programs flatfloor flatfloor-mainframe flatfloor-link-emu flatfloor-onboard flatfloor-plant)
flatfloor_test(test_scenario_runs SOURCES test_scenario_runs.cpp DEPS nlohmann_json::nlohmann_json
               LABELS scenario)
flatfloor_test(test_ace SOURCES test_ace.cpp DEPS flatfloor_ace GTest::gmock LABELS unit)
# An ACE plan flown through the executive on the plant, then fitted (issue 7's path end to end).
flatfloor_test(test_ace_run SOURCES test_ace_run.cpp DEPS nlohmann_json::nlohmann_json flatfloor_log
               LABELS scenario)
add_dependencies(test_ace_run flatfloor-calib)
# The plan flown on a TOM-B that runs by itself (flatfloor ace --link), in real time, and the
# executive's own log fitted: the vehicle's half of issue 7. Alone: a real-time flight beside
# tests that run the loop at a hundred times real time on two cores is a loaded board's, whose
# late cycles spoil the fit (docs/calibration.md, "On the vehicle").
flatfloor_test(test_ace_vehicle SOURCES test_ace_vehicle.cpp
               DEPS flatfloor_launcher flatfloor_log nlohmann_json::nlohmann_json LABELS scenario
               PROPERTIES RUN_SERIAL TRUE)
# The same over kernel CAN: only inside the vcan rig.
flatfloor_test(test_ace_vehicle_vcan SOURCES test_ace_vehicle.cpp
               DEPS flatfloor_launcher flatfloor_log nlohmann_json::nlohmann_json LABELS vcan)
target_compile_definitions(test_ace_vehicle_vcan PRIVATE FLATFLOOR_ACE_VCAN=1)
add_dependencies(test_ace_vehicle flatfloor-calib ${loop_programs})
add_dependencies(test_ace_vehicle_vcan flatfloor-calib ${loop_programs})
# The hold over kernel CAN: only inside the vcan rig; there also with the vehicle's build's
# flatfloor-onboard (tools/aarch64-test.sh makes it) under qemu-aarch64.
set(FLATFLOOR_AARCH64_BUILD_DIR ${PROJECT_SOURCE_DIR}/build-aarch64 CACHE PATH
    "The vehicle's build (tools/aarch64-test.sh), whose flatfloor-onboard the rig's hold flies")
flatfloor_test(test_scenario_vcan SOURCES test_scenario_vcan.cpp DEPS nlohmann_json::nlohmann_json
               LABELS vcan)
target_compile_definitions(test_scenario_vcan PRIVATE
  FLATFLOOR_AARCH64_ONBOARD="${FLATFLOOR_AARCH64_BUILD_DIR}/bin/flatfloor-onboard")
add_dependencies(test_scenario_runs ${loop_programs})
add_dependencies(test_ace_run ${loop_programs})
add_dependencies(test_scenario_vcan ${loop_programs})
