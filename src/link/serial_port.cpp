#include "flatfloor/link/serial_port.hpp"

#include <fcntl.h>
#include <poll.h>
#include <termios.h>
#include <unistd.h>

#include <array>
#include <cerrno>
#include <charconv>
#include <cstring>
#include <stdexcept>
#include <string_view>
#include <utility>

#include <fmt/format.h>

namespace flatfloor::link {

unsigned baud_constant(int baud) {
  static constexpr std::array<std::pair<int, speed_t>, 18> rates = {{
      {1200, B1200},     {2400, B2400},     {4800, B4800},     {9600, B9600},
      {19200, B19200},   {38400, B38400},   {57600, B57600},   {115200, B115200},
      {230400, B230400}, {460800, B460800}, {500000, B500000}, {576000, B576000},
      {921600, B921600}, {1000000, B1000000}, {1152000, B1152000}, {1500000, B1500000},
      {2000000, B2000000}, {3000000, B3000000}}};
  for (const auto& [rate, constant] : rates) {
    if (rate == baud) return constant;
  }
  return 0;
}

std::optional<int> inherited_descriptor(std::string_view device) {
  static constexpr std::string_view fd_prefix = "fd:";
  if (!device.starts_with(fd_prefix)) return std::nullopt;
  const std::string_view digits = device.substr(fd_prefix.size());
  int n = -1;
  const auto [end, error] = std::from_chars(digits.data(), digits.data() + digits.size(), n);
  if (digits.empty() || error != std::errc{} || end != digits.data() + digits.size() || n < 0)
    return std::nullopt;
  return n;
}

SerialPort::SerialPort(SerialConfig config) : config_(std::move(config)) {
  if (config_.device.empty()) {
    throw std::invalid_argument("serial.device: expected a device path or fd:N");
  }
  if (config_.device.starts_with("fd:")) {
    const auto n = inherited_descriptor(config_.device);
    if (!n) {
      throw std::invalid_argument(fmt::format(
          "serial.device = \"{}\": expected fd:N with N a non-negative integer (a descriptor "
          "passed by the parent process)",
          config_.device));
    }
    if (fcntl(*n, F_GETFD) < 0) {
      throw std::invalid_argument(fmt::format(
          "serial.device = \"{}\": descriptor {} is not open in this process (expected one "
          "passed by the parent process)",
          config_.device, *n));
    }
    inherited_ = *n;
  }
  if (baud_constant(config_.baud) == 0) {
    throw std::invalid_argument(fmt::format(
        "serial.baud = {}: expected a standard rate (1200 .. 3000000, e.g. 9600, 115200)",
        config_.baud));
  }
  if (config_.data_bits < 5 || config_.data_bits > 8) {
    throw std::invalid_argument(
        fmt::format("serial.data_bits = {}: expected 5, 6, 7 or 8", config_.data_bits));
  }
  if (config_.stop_bits != 1 && config_.stop_bits != 2) {
    throw std::invalid_argument(
        fmt::format("serial.stop_bits = {}: expected 1 or 2", config_.stop_bits));
  }
}

SerialPort::~SerialPort() {
  if (fd_ >= 0) close(fd_);
}

bool SerialPort::reopen() {
  if (inherited_ >= 0) {
    if (fd_ >= 0) return true;
    if (inherited_used_) return false;  // last_error_ says why it went down, and that it stays
    inherited_used_ = true;
    fd_ = inherited_;
    const int flags = fcntl(fd_, F_GETFL);
    if (flags < 0 || fcntl(fd_, F_SETFL, flags | O_NONBLOCK) != 0) {
      go_down("fcntl(O_NONBLOCK)", errno);
      return false;
    }
    // Taken up: this process's children must not hold the line open behind its back.
    if (fcntl(fd_, F_SETFD, FD_CLOEXEC) != 0) {
      go_down("fcntl(FD_CLOEXEC)", errno);
      return false;
    }
    return set_line();
  }
  if (fd_ >= 0) close(fd_);
  fd_ = open(config_.device.c_str(), O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
  if (fd_ < 0) {
    last_error_ = fmt::format("{}: open: {}", config_.device, std::strerror(errno));
    return false;
  }
  return set_line();
}

bool SerialPort::set_line() {
  termios t{};
  if (tcgetattr(fd_, &t) != 0) {
    go_down("tcgetattr (not a terminal?)", errno);
    return false;
  }
  cfmakeraw(&t);
  t.c_cflag &= ~static_cast<tcflag_t>(CSIZE | PARENB | PARODD | CSTOPB | CRTSCTS);
  static constexpr std::array<tcflag_t, 4> sizes = {CS5, CS6, CS7, CS8};
  t.c_cflag |= sizes[static_cast<std::size_t>(config_.data_bits - 5)] | CLOCAL | CREAD;
  if (config_.parity != Parity::none) t.c_cflag |= PARENB;
  if (config_.parity == Parity::odd) t.c_cflag |= PARODD;
  if (config_.stop_bits == 2) t.c_cflag |= CSTOPB;
  // VMIN = 1 with O_NONBLOCK: an empty line is EAGAIN, so that a read of 0 bytes means end of file.
  // (VMIN = 0 would return 0 for "nothing yet" and hide a hang-up.)
  t.c_cc[VMIN] = 1;
  t.c_cc[VTIME] = 0;
  const auto speed = static_cast<speed_t>(baud_constant(config_.baud));
  if (cfsetispeed(&t, speed) != 0 || cfsetospeed(&t, speed) != 0 ||
      tcsetattr(fd_, TCSANOW, &t) != 0) {
    go_down("tcsetattr", errno);
    return false;
  }
  last_error_.clear();
  return true;
}

void SerialPort::go_down(const char* why, int error) {
  last_error_ = fmt::format("{}: {}: {}", config_.device, why,
                            error != 0 ? std::strerror(error) : "end of file");
  if (inherited_ >= 0) last_error_ += " (an inherited descriptor: it stays down, nothing can reopen it)";
  if (fd_ >= 0) {
    close(fd_);
    ++disconnects_;
  }
  fd_ = -1;
}

std::size_t SerialPort::read(std::span<std::uint8_t> out) {
  if (fd_ < 0) return 0;
  const ssize_t n = ::read(fd_, out.data(), out.size());
  if (n > 0) return static_cast<std::size_t>(n);
  if (n == 0) {
    go_down("read", 0);
  } else if (errno != EAGAIN && errno != EINTR) {
    go_down("read", errno);
  }
  return 0;
}

std::size_t SerialPort::write_now(std::span<const std::uint8_t> bytes) {
  std::size_t done = 0;
  while (done < bytes.size() && fd_ >= 0) {
    const ssize_t n = ::write(fd_, bytes.data() + done, bytes.size() - done);
    if (n > 0) {
      done += static_cast<std::size_t>(n);
    } else if (n < 0 && errno == EINTR) {
      continue;
    } else if (n < 0 && errno != EAGAIN) {
      go_down("write", errno);
    } else {
      break;  // full
    }
  }
  return done;
}

bool SerialPort::write(std::span<const std::uint8_t> bytes, int timeout_ms) {
  std::size_t done = 0;
  while (true) {
    done += write_now(bytes.subspan(done));
    if (fd_ < 0) return false;
    if (done == bytes.size()) return true;
    pollfd p{fd_, POLLOUT, 0};
    if (poll(&p, 1, timeout_ms) <= 0) {
      last_error_ = fmt::format("{}: write: device full for {} ms", config_.device, timeout_ms);
      return false;
    }
  }
}

bool SerialPort::wait_readable(int timeout_ms) const {
  if (fd_ < 0) return false;
  pollfd p{fd_, POLLIN, 0};
  return poll(&p, 1, timeout_ms) > 0;
}

}  // namespace flatfloor::link
