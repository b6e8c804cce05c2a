#pragma once
// A userspace CAN bus for simulation on hosts without kernel CAN: every endpoint is one UDP socket
// joined to a multicast group on the loopback interface (as ArduPilot's SITL does), and a frame is
// one datagram (docs/udp-bus.md has the byte layout). It behaves as a SocketCAN raw socket does by
// default: an endpoint does not receive its own frames, filters follow SocketCAN's rule, every call
// is non-blocking and wait_readable is the only wait. There are no error frames on this bus: the
// error mask is accepted and never matches anything. Simulation only; never on the vehicle's build.

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "flatfloor/can/bus.hpp"

namespace flatfloor::can {

class UdpMulticastBus final : public Bus {
 public:
  static constexpr int max_send_retries = 3;
  static constexpr std::chrono::milliseconds retry_wait{1};

  // group: an IPv4 multicast address (224.0.0.0 .. 239.255.255.255); port 1..65535. Throws
  // std::invalid_argument for a bad address, std::system_error naming the failing call otherwise.
  UdpMulticastBus(const std::string& group, std::uint16_t port);
  ~UdpMulticastBus() override;
  UdpMulticastBus(const UdpMulticastBus&) = delete;
  UdpMulticastBus& operator=(const UdpMulticastBus&) = delete;

  // An invalid frame (dlc > 8, an identifier beyond 11 or 29 bits, an error frame) is refused
  // with SendStatus::error rather than cut to fit.
  SendStatus send(const Frame& frame) override;
  std::optional<Frame> receive() override;
  // True only when a frame this endpoint would receive is waiting: own, filtered-out and malformed
  // datagrams are consumed while waiting and do not wake the caller.
  bool wait_readable(std::chrono::milliseconds timeout) override;
  void set_filters(std::span<const Filter> filters) override;
  void set_error_mask(std::uint32_t mask) override;
  BusCounters counters() const override;

  // Datagrams dropped because they are not frames of this bus (size, magic, version, dlc, flags).
  std::uint64_t malformed() const { return malformed_; }
  // This endpoint's sender id, carried in every datagram it sends.
  std::uint64_t sender_id() const { return sender_id_; }
  // For a caller that polls several descriptors at once: it also becomes readable for datagrams
  // receive() drops (this endpoint's own among them), so a wake-up may bring no frame.
  int fd() const { return fd_; }

 private:
  // Reads datagrams until one passes; nullopt when none is waiting.
  std::optional<Frame> next_wanted();

  int fd_ = -1;
  std::string name_;  // "udp:GROUP:PORT", for error messages
  std::uint32_t group_ = 0;  // network byte order
  std::uint16_t port_ = 0;
  std::uint64_t sender_id_ = 0;
  std::vector<Filter> filters_{Filter{0, 0}};  // SocketCAN's default: everything
  std::optional<Frame> ready_;  // found by wait_readable, handed out by the next receive
  std::uint32_t kernel_drops_ = 0;
  std::uint64_t malformed_ = 0;
  BusCounters counters_{};
};

// One frame's datagram (docs/udp-bus.md); public so that tests can build damaged ones.
inline constexpr std::size_t udp_datagram_size = 28;
inline constexpr std::uint8_t udp_datagram_version = 1;
using UdpDatagram = std::array<std::uint8_t, udp_datagram_size>;
UdpDatagram encode_datagram(const Frame& frame, std::uint64_t sender_id);

}  // namespace flatfloor::can
