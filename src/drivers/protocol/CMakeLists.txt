# The executive's device interfaces as a header-only target: the drivers and the node emulators
# need their types (include/flatfloor/onboard/devices.hpp) but not the executive's library.
add_library(flatfloor_onboard_devices INTERFACE)
target_include_directories(flatfloor_onboard_devices INTERFACE ${PROJECT_SOURCE_DIR}/include)

# TOM-B's device protocol on CAN (docs/can.md): frame encoders and checking decoders, shared by
# the host's drivers and the node emulators; the decoder that names frames as the DBC does.
flatfloor_library(flatfloor_device_protocol
  SOURCES protocol.cpp
  DEPS flatfloor_can flatfloor_onboard_devices)
target_link_libraries(flatfloor_device_protocol PRIVATE fmt::fmt-header-only)
