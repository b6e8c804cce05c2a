#pragma once
// A CAN bus from its spelling on a command line or in a config (docs/simulation.md):
//   udp:GROUP:PORT   the userspace bus on loopback multicast (UdpMulticastBus), for simulation on
//                    a host without kernel CAN, e.g. udp:239.255.70.1:47001
//   anything else    a SocketCAN interface name (SocketCanBus), e.g. vcan0, can0

#include <memory>
#include <string>

#include "flatfloor/can/bus.hpp"

namespace flatfloor::can {

// Throws std::invalid_argument naming the spec and what was expected for a malformed udp: spec,
// and whatever the bus's constructor throws (std::system_error) when it cannot be opened.
std::unique_ptr<Bus> open_bus(const std::string& spec);

}  // namespace flatfloor::can
