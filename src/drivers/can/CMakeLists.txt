# The CAN Bus interface, its SocketCAN implementation and the in-process loopback bus.
flatfloor_library(flatfloor_can
  SOURCES
    error_frame.cpp
    frame.cpp
    loopback.cpp
    socket_options.cpp
    socketcan.cpp)
