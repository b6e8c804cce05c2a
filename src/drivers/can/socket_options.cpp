#include "flatfloor/can/socket_options.hpp"

#include <cerrno>
#include <cstring>
#include <system_error>

namespace flatfloor::can {

bool option_unknown(int error) {
  // The kernel answers ENOPROTOOPT for an option it does not know, and so does qemu-user for one
  // it does not translate; EOPNOTSUPP is a protocol's "not on this socket type".
  return error == ENOPROTOOPT || error == EOPNOTSUPP;
}

std::optional<MissingOption> set_optional(const SetOption& set, int level, int name,
                                          const void* value, socklen_t size, const char* option,
                                          const char* cost, const std::string& interface) {
  const int error = set(level, name, value, size);
  if (error == 0) return std::nullopt;
  if (!option_unknown(error))
    throw std::system_error(error, std::generic_category(),
                            "SocketCAN " + interface + ": setsockopt(" + option + ")");
  return MissingOption{option, std::strerror(error), cost};
}

ReceiveOptions set_receive_options(const SetOption& set, const std::string& interface) {
  ReceiveOptions r;
  const int on = 1;
  const auto missing = [&](int name, const char* option, const char* cost) {
    auto m = set_optional(set, SOL_SOCKET, name, &on, sizeof on, option, cost, interface);
    if (m) r.missing.push_back(*m);
    return m.has_value();
  };
  r.drops_counted = !missing(SO_RXQ_OVFL, "SO_RXQ_OVFL",
                             "frames lost in the receive queue are not counted (rx_dropped stays "
                             "0); a lost answer still shows as an incomplete cycle, a lost "
                             "heartbeat as the node lost");
  if (missing(SO_TIMESTAMPNS, "SO_TIMESTAMPNS",
              "the kernel's receive time is taken in microseconds (SO_TIMESTAMP) instead")) {
    r.time = ReceiveTime::microseconds;
    if (missing(SO_TIMESTAMP, "SO_TIMESTAMP", "frames carry no receive time (timestamp 0)"))
      r.time = ReceiveTime::none;
  }
  return r;
}

std::string describe(const MissingOption& missing, const std::string& interface) {
  return "SocketCAN " + interface + ": " + missing.option + " not available (" + missing.reason +
         "): " + missing.cost;
}

}  // namespace flatfloor::can
