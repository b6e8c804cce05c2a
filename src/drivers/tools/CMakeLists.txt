# flatfloor-can-devices: decode candump logs of the device protocol; run one emulated node (so it
# needs the plant's nodes, which an onboard-only build leaves out).
if(NOT FLATFLOOR_ONBOARD_ONLY)
  flatfloor_executable(flatfloor-can-devices SOURCES flatfloor_can_devices.cpp
    DEPS flatfloor_device_protocol flatfloor_plant_nodes flatfloor_link flatfloor_log CLI11::CLI11
         fmt::fmt)
endif()
