# Simulation infrastructure: the lockstep clock protocol between processes (also in the vehicle's
# build: flatfloor-onboard --lockstep), and, off the hardware path, the userspace CAN bus and the
# scenario launcher.
add_subdirectory(lockstep)
if(NOT FLATFLOOR_ONBOARD_ONLY)
  add_subdirectory(udp_bus)
  add_subdirectory(launcher)
endif()
