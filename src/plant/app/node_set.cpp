#include "node_set.hpp"

#include <poll.h>

#include <cerrno>
#include <cstring>
#include <stdexcept>

#include "flatfloor/can/open_bus.hpp"
#include "flatfloor/can/socketcan.hpp"
#include "flatfloor/can/udp_bus.hpp"

namespace flatfloor::plant {

namespace {

std::uint8_t id(int value) { return static_cast<std::uint8_t>(value); }

// A descriptor to poll together with the lockstep pipes, for the buses open_bus makes.
int descriptor(can::Bus& bus) {
  if (auto* udp = dynamic_cast<can::UdpMulticastBus*>(&bus)) return udp->fd();
  if (auto* socket = dynamic_cast<can::SocketCanBus*>(&bus)) return socket->fd();
  return -1;
}

}  // namespace

NodeSet::NodeSet(const std::string& spec, const PlantSettings& s, std::chrono::nanoseconds period)
    : monitor_(can::open_bus(spec)),
      monitor_fd_(descriptor(*monitor_)),
      counters_bus_(can::open_bus(spec)),
      dacs_bus_(can::open_bus(spec)),
      resolvers_bus_(can::open_bus(spec)),
      inertial_bus_(can::open_bus(spec)),
      navigation_bus_(can::open_bus(spec)),
      counters_(*counters_bus_, id(s.nodes.counters), period,
                std::chrono::nanoseconds(std::llround(s.body.counter_tick * 1e9)), 3 * period),
      dacs_(*dacs_bus_, id(s.nodes.dacs), period, 3 * period),
      resolvers_(*resolvers_bus_, id(s.nodes.resolvers), period, s.resolvers.bits),
      inertial_(*inertial_bus_, id(s.nodes.inertial), period),
      navigation_(*navigation_bus_, id(s.nodes.navigation), period) {}

bool NodeSet::serve(const std::function<void(const can::Frame&)>& seen) {
  bool any = false;
  for (;;) {
    bool now = false;
    while (const auto f = monitor_->receive()) {
      seen(*f);
      now = true;
    }
    for (Node* n : nodes()) now = n->poll() || now;
    if (!now) return any;
    any = true;
  }
}

void NodeSet::wait(int fd, std::chrono::milliseconds timeout) {
  if (monitor_fd_ < 0) {
    // Without a descriptor the pipe is looked at between short waits on the bus.
    monitor_->wait_readable(fd >= 0 ? std::min(timeout, std::chrono::milliseconds(1)) : timeout);
    return;
  }
  pollfd fds[2] = {{monitor_fd_, POLLIN, 0}, {fd, POLLIN, 0}};
  if (::poll(fds, fd >= 0 ? 2 : 1, static_cast<int>(timeout.count())) < 0 && errno != EINTR)
    throw std::runtime_error(std::string("poll: ") + std::strerror(errno));
}

void NodeSet::advance(std::chrono::nanoseconds dt) {
  for (Node* n : nodes()) n->advance(dt);
}

void NodeSet::before_sync(const std::function<void()>& hook) {
  for (Node* n : nodes()) n->set_before_sync(hook);
}

}  // namespace flatfloor::plant
