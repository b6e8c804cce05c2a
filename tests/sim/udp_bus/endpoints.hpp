#pragma once
// A multicast group and port of their own for every bus a test opens, so that ctest's parallel
// runs (one process per test) never hear each other: the group's low 16 bits and the port carry
// the pid (up to 22 bits), the port's low 6 bits a count within the process.

#include <unistd.h>

#include <cstdint>
#include <string>

namespace flatfloor::can::testing {

struct Address {
  std::string group;
  std::uint16_t port = 0;
  std::string spec() const { return "udp:" + group + ":" + std::to_string(port); }
};

inline Address fresh_address() {
  static unsigned count = 0;
  const auto pid = static_cast<unsigned>(getpid());
  Address a;
  a.group = "239.255." + std::to_string((pid >> 8) & 0xFF) + "." + std::to_string(pid & 0xFF);
  a.port = static_cast<std::uint16_t>(40000 + ((pid >> 16) & 0x3F) * 64 + (count++ % 64));
  return a;
}

}  // namespace flatfloor::can::testing
