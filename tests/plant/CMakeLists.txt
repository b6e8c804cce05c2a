# TOM-B's rigid-body model and the executive's devices over it, against hand-worked figures.
flatfloor_test(test_plant_dynamics SOURCES test_plant_dynamics.cpp DEPS flatfloor_plant_in_process
               LABELS unit)
# The sensor models' statistics with fixed seeds.
flatfloor_test(test_plant_sensors SOURCES test_plant_sensors.cpp DEPS flatfloor_plant_sensors
               LABELS unit)
# config/plant.toml: the loader, its errors, the built-in defaults.
flatfloor_test(test_plant_settings SOURCES test_plant_settings.cpp DEPS flatfloor_plant_settings GTest::gmock
               LABELS unit)
# The executive holding the default plant (noisy sensors, ch. 4.4 effects) in one process.
flatfloor_test(test_plant_closed_loop SOURCES test_plant_closed_loop.cpp
               DEPS flatfloor_plant_in_process flatfloor_plant_settings LABELS unit)
# flatfloor-plant as a process in lockstep over the UDP bus, this test its onboard follower.
find_package(nlohmann_json 3 REQUIRED)
flatfloor_test(test_plant_process SOURCES test_plant_process.cpp
               DEPS flatfloor_drivers flatfloor_can_udp flatfloor_lockstep flatfloor_log
                    flatfloor_plant_settings nlohmann_json::nlohmann_json GTest::gmock LABELS unit)
add_dependencies(test_plant_process flatfloor-plant)
# The plant's run log (a private header of the plant's program): the frames of one instant in id order.
flatfloor_test(test_plant_run_log SOURCES test_plant_run_log.cpp DEPS flatfloor_plant_process
               LABELS unit)
target_include_directories(test_plant_run_log PRIVATE ${PROJECT_SOURCE_DIR}/src/plant/app)
