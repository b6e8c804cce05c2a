# The TOM-B executive (report ch. 4, Appendix 7): vehicle config, PMAJOR's routines, the device
# interfaces and the major cycle. Standard library, Eigen and header-only fmt and toml++ only, so
# it cross-compiles for the vehicle's board.
flatfloor_library(flatfloor_onboard
  SOURCES
    decision.cpp
    executive.cpp
    frames.cpp
    motors.cpp
    periodic_loop.cpp
    thrusters.cpp
    update.cpp
    vehicle_config.cpp
  DEPS flatfloor_types Eigen3::Eigen)
target_link_libraries(flatfloor_onboard PRIVATE fmt::fmt-header-only)
# Debian's tomlplusplus::tomlplusplus links its x86-64 shared library; the header-only mode needs
# nothing but the headers, which an aarch64 build can use as they are.
get_target_property(toml_include tomlplusplus::tomlplusplus INTERFACE_INCLUDE_DIRECTORIES)
target_include_directories(flatfloor_onboard SYSTEM PRIVATE ${toml_include})
target_compile_definitions(flatfloor_onboard PRIVATE TOML_HEADER_ONLY=1)
