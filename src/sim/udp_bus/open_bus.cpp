#include "flatfloor/can/open_bus.hpp"

#include <charconv>
#include <stdexcept>
#include <string_view>

#include "flatfloor/can/socketcan.hpp"
#include "flatfloor/can/udp_bus.hpp"

namespace flatfloor::can {

std::unique_ptr<Bus> open_bus(const std::string& spec) {
  static constexpr std::string_view prefix = "udp:";
  if (spec.compare(0, prefix.size(), prefix) != 0) return std::make_unique<SocketCanBus>(spec);
  const auto expected = [&](const std::string& what) {
    return std::invalid_argument("CAN bus \"" + spec + "\": expected udp:GROUP:PORT, " + what);
  };
  const std::size_t colon = spec.rfind(':');
  if (colon < prefix.size()) throw expected("with a port after the group");
  const std::string group = spec.substr(prefix.size(), colon - prefix.size());
  const std::string port_text = spec.substr(colon + 1);
  unsigned port = 0;
  const auto [end, error] =
      std::from_chars(port_text.data(), port_text.data() + port_text.size(), port);
  if (port_text.empty() || error != std::errc{} || end != port_text.data() + port_text.size() ||
      port < 1 || port > 65535) {
    throw expected("PORT an integer 1..65535, not \"" + port_text + "\"");
  }
  // The group is checked by the bus, whose message names the spec too.
  return std::make_unique<UdpMulticastBus>(group, static_cast<std::uint16_t>(port));
}

}  // namespace flatfloor::can
