# The executive's device clients on CAN: DeviceNetwork and the DownCounters, Dacs, Resolvers,
# InertialSampler and Navigation it serves.
flatfloor_library(flatfloor_drivers
  SOURCES device_network.cpp
  DEPS flatfloor_device_protocol flatfloor_can flatfloor_onboard_devices)
target_link_libraries(flatfloor_drivers PRIVATE fmt::fmt)
