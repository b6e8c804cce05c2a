# The userspace CAN bus on real loopback multicast sockets, and the drivers' protocol over it.
flatfloor_test(test_udp_bus SOURCES test_udp_bus.cpp DEPS flatfloor_can_udp LABELS unit)
flatfloor_test(test_udp_conversation SOURCES test_udp_conversation.cpp
  DEPS flatfloor_can_udp flatfloor_drivers flatfloor_plant_nodes LABELS unit)
