# flatfloor-plant: the plant behind its CAN device nodes, the run log, and the lockstep's leader.
# The logic is a library (the nodes on their endpoints, one run, the two clocks); main is thin.
find_package(nlohmann_json 3 REQUIRED)
flatfloor_library(flatfloor_plant_process
  SOURCES
    node_set.cpp
    plant_run.cpp
    process.cpp
    run_log.cpp
  DEPS flatfloor_plant_dynamics flatfloor_plant_sensors flatfloor_plant_settings
       flatfloor_plant_nodes flatfloor_can_udp flatfloor_log flatfloor_lockstep CLI11::CLI11)
target_link_libraries(flatfloor_plant_process PRIVATE fmt::fmt nlohmann_json::nlohmann_json)

flatfloor_executable(flatfloor-plant SOURCES main.cpp DEPS flatfloor_plant_process CLI11::CLI11)
