# TOM-B's device nodes, emulated on any CAN bus: the device side of docs/can.md.
flatfloor_library(flatfloor_plant_nodes
  SOURCES nodes.cpp
  DEPS flatfloor_device_protocol flatfloor_can flatfloor_onboard_devices)
