#include "flatfloor/can/udp_bus.hpp"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <cstring>
#include <random>
#include <stdexcept>
#include <system_error>
#include <utility>

namespace flatfloor::can {
namespace {

constexpr std::array<std::uint8_t, 4> magic = {'F', 'F', 'C', 'B'};

[[noreturn]] void fail(const std::string& name, const char* call) {
  throw std::system_error(errno, std::generic_category(), name + ": " + call);
}

void set_option(int fd, int level, int option, const void* value, socklen_t size,
                const std::string& name, const char* what) {
  if (setsockopt(fd, level, option, value, size) != 0) fail(name, what);
}

// Unique among the endpoints of this process (the counter) and, with 64 random bits drawn once,
// among those of every other process on the host: pids alone repeat across pid namespaces.
std::uint64_t next_sender_id() {
  static const std::uint64_t base = [] {
    std::random_device device;
    return (static_cast<std::uint64_t>(device()) << 32) ^ device();
  }();
  static std::atomic<std::uint64_t> count{0};
  return base + count.fetch_add(1);
}

void put_be(std::uint8_t* out, std::uint64_t value, int bytes) {
  for (int i = bytes - 1; i >= 0; --i) {
    out[i] = static_cast<std::uint8_t>(value);
    value >>= 8;
  }
}

std::uint64_t get_be(const std::uint8_t* in, int bytes) {
  std::uint64_t value = 0;
  for (int i = 0; i < bytes; ++i) value = (value << 8) | in[i];
  return value;
}

bool valid_identifier(const Frame& frame) {
  return frame.id <= (frame.extended ? eff_mask : sff_mask);
}

// The frame in a well-formed datagram from another endpoint; nullopt for a malformed one.
std::optional<Frame> decode(const std::uint8_t* d) {
  if (!std::equal(magic.begin(), magic.end(), d) || d[4] != udp_datagram_version || d[5] > max_dlc ||
      d[6] != 0 || d[7] != 0) {
    return std::nullopt;
  }
  const auto can_id = static_cast<std::uint32_t>(get_be(d + 16, 4));
  if ((can_id & err_flag) != 0) return std::nullopt;
  Frame frame;
  frame.extended = (can_id & eff_flag) != 0;
  frame.remote = (can_id & rtr_flag) != 0;
  frame.id = can_id & ~(eff_flag | rtr_flag);
  if (!valid_identifier(frame)) return std::nullopt;
  frame.dlc = d[5];
  std::copy(d + 20, d + 20 + frame.dlc, frame.data.begin());
  return frame;
}

}  // namespace

UdpDatagram encode_datagram(const Frame& frame, std::uint64_t sender_id) {
  UdpDatagram d{};
  std::copy(magic.begin(), magic.end(), d.begin());
  d[4] = udp_datagram_version;
  d[5] = frame.dlc;
  put_be(d.data() + 8, sender_id, 8);
  put_be(d.data() + 16, raw_id(frame), 4);
  std::copy(frame.data.begin(), frame.data.begin() + std::min<std::size_t>(frame.dlc, max_dlc),
            d.begin() + 20);
  return d;
}

UdpMulticastBus::UdpMulticastBus(const std::string& group, std::uint16_t port)
    : name_("udp:" + group + ":" + std::to_string(port)), port_(port),
      sender_id_(next_sender_id()) {
  in_addr address{};
  if (inet_pton(AF_INET, group.c_str(), &address) != 1 || !IN_MULTICAST(ntohl(address.s_addr))) {
    throw std::invalid_argument("CAN bus \"" + name_ + "\": expected an IPv4 multicast group, 224.0.0.0 .. "
                                        "239.255.255.255 (e.g. 239.255.70.1)");
  }
  if (port == 0) throw std::invalid_argument("CAN bus \"" + name_ + "\": expected a port, 1..65535");
  group_ = address.s_addr;
  fd_ = socket(AF_INET, SOCK_DGRAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
  if (fd_ < 0) fail(name_, "socket(AF_INET, SOCK_DGRAM)");
  try {
    const int on = 1;
    const int off = 0;
    // Every endpoint of the bus binds the same group and port.
    set_option(fd_, SOL_SOCKET, SO_REUSEADDR, &on, sizeof on, name_, "setsockopt(SO_REUSEADDR)");
    set_option(fd_, SOL_SOCKET, SO_RXQ_OVFL, &on, sizeof on, name_, "setsockopt(SO_RXQ_OVFL)");
    set_option(fd_, SOL_SOCKET, SO_TIMESTAMPNS, &on, sizeof on, name_,
               "setsockopt(SO_TIMESTAMPNS)");
    sockaddr_in local{};
    local.sin_family = AF_INET;
    local.sin_port = htons(port_);
    // Bound to the group, not INADDR_ANY: unicast datagrams to the port do not reach the bus.
    local.sin_addr.s_addr = group_;
    if (bind(fd_, reinterpret_cast<sockaddr*>(&local), sizeof local) != 0) fail(name_, "bind");
    // Loopback only, and without the MULTICAST flag on lo (which a fresh lo lacks and only root
    // may set): joining on 127.0.0.1 and sending through IP_MULTICAST_IF 127.0.0.1 is enough.
    // Without IP_MULTICAST_IF the datagrams would leave by the default route's interface.
    ip_mreq membership{};
    membership.imr_multiaddr.s_addr = group_;
    membership.imr_interface.s_addr = htonl(INADDR_LOOPBACK);
    set_option(fd_, IPPROTO_IP, IP_ADD_MEMBERSHIP, &membership, sizeof membership, name_,
               "setsockopt(IP_ADD_MEMBERSHIP on 127.0.0.1)");
    in_addr interface{};
    interface.s_addr = htonl(INADDR_LOOPBACK);
    set_option(fd_, IPPROTO_IP, IP_MULTICAST_IF, &interface, sizeof interface, name_,
               "setsockopt(IP_MULTICAST_IF 127.0.0.1)");
    set_option(fd_, IPPROTO_IP, IP_MULTICAST_LOOP, &on, sizeof on, name_,
               "setsockopt(IP_MULTICAST_LOOP)");
    // TTL 0: the kernel keeps the datagram on this host whatever the routes say.
    set_option(fd_, IPPROTO_IP, IP_MULTICAST_TTL, &off, sizeof off, name_,
               "setsockopt(IP_MULTICAST_TTL)");
    // Only this socket's own membership counts, not groups other sockets on the host joined.
    set_option(fd_, IPPROTO_IP, IP_MULTICAST_ALL, &off, sizeof off, name_,
               "setsockopt(IP_MULTICAST_ALL)");
  } catch (...) {
    close(fd_);
    throw;
  }
}

UdpMulticastBus::~UdpMulticastBus() { close(fd_); }

SendStatus UdpMulticastBus::send(const Frame& frame) {
  if (frame.dlc > max_dlc || frame.error || !valid_identifier(frame)) return SendStatus::error;
  const UdpDatagram datagram = encode_datagram(frame, sender_id_);
  sockaddr_in to{};
  to.sin_family = AF_INET;
  to.sin_port = htons(port_);
  to.sin_addr.s_addr = group_;
  for (int attempt = 0;; ++attempt) {
    const ssize_t n = sendto(fd_, datagram.data(), datagram.size(), 0,
                             reinterpret_cast<const sockaddr*>(&to), sizeof to);
    if (n == static_cast<ssize_t>(datagram.size())) {
      ++counters_.sent;
      return SendStatus::sent;
    }
    if (n >= 0 || (errno != ENOBUFS && errno != EAGAIN)) return SendStatus::error;
    if (attempt == max_send_retries) break;
    ++counters_.tx_retries;
    pollfd p{fd_, POLLOUT, 0};
    poll(&p, 1, static_cast<int>(retry_wait.count()));
  }
  ++counters_.tx_dropped;
  return SendStatus::busy;
}

std::optional<Frame> UdpMulticastBus::next_wanted() {
  // One byte more than a datagram, so that an oversized one shows as such.
  std::array<std::uint8_t, udp_datagram_size + 1> buffer{};
  alignas(cmsghdr) char control[CMSG_SPACE(sizeof(timespec)) + CMSG_SPACE(sizeof(std::uint32_t))];
  while (true) {
    iovec io{buffer.data(), buffer.size()};
    msghdr message{};
    message.msg_iov = &io;
    message.msg_iovlen = 1;
    message.msg_control = control;
    message.msg_controllen = sizeof control;
    const ssize_t n = recvmsg(fd_, &message, MSG_DONTWAIT);
    if (n < 0) return std::nullopt;  // EAGAIN: nothing waiting
    std::chrono::nanoseconds stamp{0};
    for (cmsghdr* c = CMSG_FIRSTHDR(&message); c != nullptr; c = CMSG_NXTHDR(&message, c)) {
      if (c->cmsg_level != SOL_SOCKET) continue;
      if (c->cmsg_type == SO_TIMESTAMPNS) {
        timespec t{};
        std::memcpy(&t, CMSG_DATA(c), sizeof t);
        stamp = std::chrono::seconds(t.tv_sec) + std::chrono::nanoseconds(t.tv_nsec);
      } else if (c->cmsg_type == SO_RXQ_OVFL) {
        std::uint32_t drops = 0;
        std::memcpy(&drops, CMSG_DATA(c), sizeof drops);
        // Cumulative and wrapping at 2^32, as on a CAN socket.
        counters_.rx_dropped += static_cast<std::uint32_t>(drops - kernel_drops_);
        kernel_drops_ = drops;
      }
    }
    if (n != static_cast<ssize_t>(udp_datagram_size)) {
      ++malformed_;
      continue;
    }
    std::optional<Frame> frame = decode(buffer.data());
    if (!frame) {
      ++malformed_;
      continue;
    }
    if (get_be(buffer.data() + 8, 8) == sender_id_) continue;  // our own, looped back
    if (std::none_of(filters_.begin(), filters_.end(),
                     [&](const Filter& f) { return matches(f, *frame); })) {
      continue;
    }
    frame->timestamp = stamp;
    return frame;
  }
}

std::optional<Frame> UdpMulticastBus::receive() {
  std::optional<Frame> frame = std::exchange(ready_, std::nullopt);
  if (!frame) frame = next_wanted();
  if (frame) ++counters_.received;
  return frame;
}

bool UdpMulticastBus::wait_readable(std::chrono::milliseconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (!ready_) {
    ready_ = next_wanted();
    if (ready_) break;
    const auto left = std::chrono::ceil<std::chrono::milliseconds>(
        deadline - std::chrono::steady_clock::now());
    if (left.count() <= 0) return false;
    pollfd p{fd_, POLLIN, 0};
    if (poll(&p, 1, static_cast<int>(left.count())) <= 0) return false;
  }
  return true;
}

void UdpMulticastBus::set_filters(std::span<const Filter> filters) {
  filters_.assign(filters.begin(), filters.end());
}

void UdpMulticastBus::set_error_mask(std::uint32_t /*mask*/) {
  // Nothing reports bus errors on this bus, so no mask can select any.
}

BusCounters UdpMulticastBus::counters() const { return counters_; }

}  // namespace flatfloor::can
