# TOM-B's device protocol on CAN (docs/can.md): frame encoders and checking decoders, shared by
# the host's drivers and the node emulators; the decoder that names frames as the DBC does.
flatfloor_library(flatfloor_device_protocol
  SOURCES protocol.cpp
  DEPS flatfloor_can flatfloor_onboard_devices)
target_link_libraries(flatfloor_device_protocol PRIVATE fmt::fmt)
