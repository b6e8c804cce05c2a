#include "flatfloor/can/socketcan.hpp"

#include <linux/can.h>
#include <linux/can/raw.h>
#include <net/if.h>
#include <poll.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <iostream>
#include <system_error>
#include <utility>
#include <vector>

namespace flatfloor::can {
namespace {

static_assert(eff_flag == CAN_EFF_FLAG && rtr_flag == CAN_RTR_FLAG && err_flag == CAN_ERR_FLAG &&
              sff_mask == CAN_SFF_MASK && eff_mask == CAN_EFF_MASK &&
              inv_filter == CAN_INV_FILTER);

[[noreturn]] void fail(const std::string& interface, const char* call) {
  const int code = errno;
  std::string what = "SocketCAN " + interface + ": " + call;
  if (code == EAFNOSUPPORT) {
    what += " (this kernel has no CAN support; run CAN tests inside tests/rig/vcan-run)";
  }
  throw std::system_error(code, std::generic_category(), what);
}

void set_option(int fd, int level, int name, const void* value, socklen_t size,
                const std::string& interface, const char* what) {
  if (setsockopt(fd, level, name, value, size) != 0) fail(interface, what);
}

can_frame to_kernel(const Frame& frame) {
  can_frame out{};
  out.can_id = raw_id(frame);
  out.can_dlc = frame.dlc;
  std::memcpy(out.data, frame.data.data(), max_dlc);
  return out;
}

Frame from_kernel(const can_frame& in) {
  Frame frame;
  frame.error = (in.can_id & CAN_ERR_FLAG) != 0;
  frame.extended = !frame.error && (in.can_id & CAN_EFF_FLAG) != 0;
  frame.remote = !frame.error && (in.can_id & CAN_RTR_FLAG) != 0;
  frame.id = in.can_id & (frame.error ? CAN_ERR_MASK : frame.extended ? CAN_EFF_MASK : CAN_SFF_MASK);
  frame.dlc = in.can_dlc > max_dlc ? static_cast<std::uint8_t>(max_dlc) : in.can_dlc;
  std::memcpy(frame.data.data(), in.data, max_dlc);
  return frame;
}

bool wait_for(int fd, short events, std::chrono::milliseconds timeout) {
  pollfd p{fd, events, 0};
  return poll(&p, 1, static_cast<int>(timeout.count())) > 0 && (p.revents & events) != 0;
}

}  // namespace

SocketCanBus::SocketCanBus(const std::string& interface) : interface_(interface) {
  fd_ = socket(PF_CAN, SOCK_RAW | SOCK_NONBLOCK | SOCK_CLOEXEC, CAN_RAW);
  if (fd_ < 0) fail(interface, "socket(AF_CAN)");
  try {
    ifreq request{};
    if (interface.size() >= sizeof request.ifr_name) {
      errno = ENAMETOOLONG;
      fail(interface, "interface name");
    }
    std::strncpy(request.ifr_name, interface.c_str(), sizeof request.ifr_name - 1);
    if (ioctl(fd_, SIOCGIFINDEX, &request) != 0) fail(interface, "ioctl(SIOCGIFINDEX)");
    const auto options = set_receive_options(setter(), interface);
    for (const auto& m : options.missing) note(m);
    sockaddr_can address{};
    address.can_family = AF_CAN;
    address.can_ifindex = request.ifr_ifindex;
    if (bind(fd_, reinterpret_cast<sockaddr*>(&address), sizeof address) != 0) {
      fail(interface, "bind");
    }
  } catch (...) {
    close(fd_);
    throw;
  }
}

SocketCanBus::~SocketCanBus() { close(fd_); }

SendStatus SocketCanBus::send(const Frame& frame) {
  if (frame.dlc > max_dlc) return SendStatus::error;
  const can_frame out = to_kernel(frame);
  for (int attempt = 0;; ++attempt) {
    if (write(fd_, &out, sizeof out) == static_cast<ssize_t>(sizeof out)) {
      ++counters_.sent;
      return SendStatus::sent;
    }
    if (errno != ENOBUFS && errno != EAGAIN) return SendStatus::error;
    if (attempt == max_send_retries) break;
    ++counters_.tx_retries;
    // ENOBUFS does not make a CAN socket unwritable in poll's sense (POLLOUT stays set), so the
    // wait is a plain pause that gives the interface queue time to drain.
    poll(nullptr, 0, static_cast<int>(retry_wait.count()));
  }
  ++counters_.tx_dropped;
  return SendStatus::busy;
}

std::optional<Frame> SocketCanBus::next() {
  for (;;) {
    can_frame in{};
    iovec io{&in, sizeof in};
    alignas(cmsghdr) char control[CMSG_SPACE(sizeof(timespec)) + CMSG_SPACE(sizeof(std::uint32_t))];
    msghdr message{};
    message.msg_iov = &io;
    message.msg_iovlen = 1;
    message.msg_control = control;
    message.msg_controllen = sizeof control;
    const ssize_t n = recvmsg(fd_, &message, MSG_DONTWAIT);
    if (n != static_cast<ssize_t>(sizeof in)) return std::nullopt;
    Frame frame = from_kernel(in);
    for (cmsghdr* c = CMSG_FIRSTHDR(&message); c != nullptr; c = CMSG_NXTHDR(&message, c)) {
      if (c->cmsg_level != SOL_SOCKET) continue;
      if (c->cmsg_type == SO_TIMESTAMPNS) {
        timespec stamp{};
        std::memcpy(&stamp, CMSG_DATA(c), sizeof stamp);
        frame.timestamp = std::chrono::seconds(stamp.tv_sec) + std::chrono::nanoseconds(stamp.tv_nsec);
      } else if (c->cmsg_type == SO_TIMESTAMP) {
        timeval stamp{};
        std::memcpy(&stamp, CMSG_DATA(c), sizeof stamp);
        frame.timestamp = std::chrono::seconds(stamp.tv_sec) + std::chrono::microseconds(stamp.tv_usec);
      } else if (c->cmsg_type == SO_RXQ_OVFL) {
        std::uint32_t drops = 0;
        std::memcpy(&drops, CMSG_DATA(c), sizeof drops);
        // The kernel's counter is cumulative and wraps at 2^32; the difference counts new drops.
        counters_.rx_dropped += static_cast<std::uint32_t>(drops - kernel_drops_);
        kernel_drops_ = drops;
      }
    }
    // Error frames answer to the error mask, not to the filters (as in the kernel).
    if (filter_here_ && !frame.error &&
        std::none_of(filters_.begin(), filters_.end(),
                     [&](const Filter& f) { return matches(f, frame); }))
      continue;
    return frame;
  }
}

std::optional<Frame> SocketCanBus::receive() {
  std::optional<Frame> frame = std::exchange(ready_, std::nullopt);
  if (!frame) frame = next();
  if (!frame) return std::nullopt;
  ++counters_.received;
  if (frame->error) ++counters_.error_frames;
  return frame;
}

bool SocketCanBus::wait_readable(std::chrono::milliseconds timeout) {
  if (!filter_here_) return wait_for(fd_, POLLIN, timeout);
  // A readable socket may hold only frames the filters drop: ready only with a wanted one.
  const auto give_up = std::chrono::steady_clock::now() + timeout;
  while (!ready_) {
    ready_ = next();
    if (ready_) break;
    const auto left =
        std::chrono::ceil<std::chrono::milliseconds>(give_up - std::chrono::steady_clock::now());
    if (left.count() <= 0 || !wait_for(fd_, POLLIN, left)) return false;
  }
  return true;
}

void SocketCanBus::set_filters(std::span<const Filter> filters) {
  std::vector<can_filter> kernel;
  kernel.reserve(filters.size());
  for (const Filter& f : filters) kernel.push_back(can_filter{f.id, f.mask});
  filters_.assign(filters.begin(), filters.end());
  const auto missing = set_optional(
      setter(),
      SOL_CAN_RAW, CAN_RAW_FILTER, kernel.data(),
      static_cast<socklen_t>(kernel.size() * sizeof(can_filter)), "CAN_RAW_FILTER",
      "the receive filters are applied in the program: every frame on the bus is copied to this "
      "socket (more CPU, and its receive queue fills sooner)",
      interface_);
  if (missing) note(*missing);
  filter_here_ = missing.has_value();
}

void SocketCanBus::set_error_mask(std::uint32_t mask) {
  const can_err_mask_t kernel = mask & CAN_ERR_MASK;
  const auto missing = set_optional(
      setter(),
      SOL_CAN_RAW, CAN_RAW_ERR_FILTER, &kernel, sizeof kernel, "CAN_RAW_ERR_FILTER",
      "no error frames are received: a bus-off or error-passive controller is not reported as "
      "such; a bus that is off still ends the run as lost heartbeats (FLAG -1 within 3 major "
      "cycles) or failed sends",
      interface_);
  if (missing) note(*missing);
}

SetOption SocketCanBus::setter() const {
  return [fd = fd_](int level, int name, const void* value, socklen_t size) {
    return setsockopt(fd, level, name, value, size) == 0 ? 0 : errno;
  };
}

void SocketCanBus::note(const MissingOption& missing) {
  for (const auto& m : missing_)
    if (m.option == missing.option) return;
  missing_.push_back(missing);
  std::cerr << describe(missing, interface_) << '\n';
}

BusCounters SocketCanBus::counters() const { return counters_; }

void SocketCanBus::set_receive_buffer(int bytes) {
  set_option(fd_, SOL_SOCKET, SO_RCVBUF, &bytes, sizeof bytes, interface_,
             "setsockopt(SO_RCVBUF)");
}

void SocketCanBus::set_send_buffer(int bytes) {
  set_option(fd_, SOL_SOCKET, SO_SNDBUF, &bytes, sizeof bytes, interface_,
             "setsockopt(SO_SNDBUF)");
}

}  // namespace flatfloor::can
