# The userspace CAN bus (UDP multicast on loopback) for simulation on hosts without kernel CAN,
# and open_bus, which picks it or SocketCAN from a bus spec. Off the vehicle's build.
flatfloor_library(flatfloor_can_udp
  SOURCES
    open_bus.cpp
    udp_bus.cpp
  DEPS flatfloor_can)
