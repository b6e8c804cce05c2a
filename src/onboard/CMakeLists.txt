# The TOM-B executive (report ch. 4, Appendix 7): vehicle config, PMAJOR's routines, the device
# interfaces and the major cycle. Standard library, Eigen, fmt and toml++ only, so
# it cross-compiles for the vehicle's board.
# The major-cycle schedule alone: the mainframe runs on the same clock without the executive.
flatfloor_library(flatfloor_cycle SOURCES periodic_loop.cpp)
flatfloor_library(flatfloor_onboard
  SOURCES
    decision.cpp
    executive.cpp
    frames.cpp
    motors.cpp
    allocation.cpp
    thrusters.cpp
    update.cpp
    vehicle_config.cpp
  DEPS flatfloor_config flatfloor_types flatfloor_cycle Eigen3::Eigen)
target_link_libraries(flatfloor_onboard PRIVATE fmt::fmt)
# The executive's device interfaces as a header-only target: the drivers and the node emulators
# need their types (include/flatfloor/onboard/devices.hpp) but not the executive's library.
add_library(flatfloor_onboard_devices INTERFACE)
target_include_directories(flatfloor_onboard_devices INTERFACE ${PROJECT_SOURCE_DIR}/include)

add_subdirectory(app)
