#pragma once
// Shared by the link tests: random messages on the word grid (so that a round trip is exact), and
// pty pairs for the serial tests.

#include <fcntl.h>
#include <poll.h>
#include <pty.h>
#include <termios.h>
#include <unistd.h>

#include <chrono>
#include <cstdint>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "flatfloor/link/messages.hpp"

namespace flatfloor::link::test {

// Messages whose values are whole words at the default scale, so that encoding loses nothing.
class MessageSource {
 public:
  explicit MessageSource(std::uint64_t seed) : rng_(seed) {}

  std::int32_t word(std::int32_t min, std::int32_t max) {
    return min + static_cast<std::int32_t>(rng_() % static_cast<std::uint64_t>(max - min + 1));
  }
  double length() { return word(-32768, 32767) / 1000.0; }
  // Inside (-pi, pi] at UA = 10000.
  double angle() { return word(-31415, 31415) / 10000.0; }

  Command command() {
    Command c{angle(), length(), length(), length(), angle(), angle(),
              word(0, 1) == 1 ? CommandMode::position : CommandMode::rate};
    return c;
  }
  Telemetry telemetry() {
    Telemetry t;
    t.yaw = angle();
    t.x = length();
    t.y = length();
    t.z = length();
    t.pitch = angle();
    t.roll = angle();
    t.flag = static_cast<ExecutiveFlag>(word(0, 1));
    t.major_cycle = static_cast<std::uint32_t>(rng_());
    t.overruns = static_cast<std::uint16_t>(word(0, 65535));
    t.uplink = LinkCounters{static_cast<std::uint64_t>(word(0, 65535)), 1, 2, 3, 4, 5,
                            static_cast<std::uint64_t>(word(0, 65535))};
    t.limited = static_cast<std::uint16_t>(word(0, z_clamped | pitch_clamped));
    t.hold = static_cast<HoldCause>(word(0, static_cast<int>(HoldCause::hardware_failure)));
    return t;
  }
  Hello hello() {
    Hello h;
    h.role = static_cast<Role>(word(0, 1));
    h.scale = Scale{static_cast<std::uint16_t>(word(1, 65535)),
                    static_cast<std::uint16_t>(word(1, 65535))};
    h.major_cycle_ms = static_cast<std::uint16_t>(word(1, 65535));
    h.mode = static_cast<CommandMode>(word(0, 1));
    h.profile = static_cast<Profile>(word(0, 1));
    return h;
  }
  // Every message type in turn, the uplink's or the downlink's.
  Message next(Direction direction) {
    const int pick = word(0, 3);
    if (direction == Direction::downlink) return pick == 0 ? Message{hello()} : Message{telemetry()};
    switch (pick) {
      case 0: return hello();
      case 1: return Stop{};
      case 2: return Abort{};
      default: return command();
    }
  }

 private:
  std::mt19937_64 rng_;
};

// A pseudo-terminal: the slave is the device under test, the master the test's end of the cable.
class PtyPair {
 public:
  // A new pty is in cooked mode, as a real tty; raw = true makes it raw from the start, for tests
  // whose far end opens the device only some time after bytes were written (a cooked line would
  // hold them back waiting for a newline).
  explicit PtyPair(bool raw = false) {
    int slave = -1;
    char name[256] = {};
    if (openpty(&master_, &slave, name, nullptr, nullptr) != 0) {
      throw std::runtime_error("openpty failed");
    }
    if (raw) {
      termios t{};
      tcgetattr(slave, &t);
      cfmakeraw(&t);
      tcsetattr(slave, TCSANOW, &t);
    }
    // The test opens the slave by name, like a device; this descriptor only keeps it alive until
    // then, and closing it now would hang up the line.
    slave_keepalive_ = slave;
    slave_name_ = name;
    fcntl(master_, F_SETFL, fcntl(master_, F_GETFL) | O_NONBLOCK);
  }
  ~PtyPair() {
    close_master();
    if (slave_keepalive_ >= 0) close(slave_keepalive_);
  }
  PtyPair(const PtyPair&) = delete;
  PtyPair& operator=(const PtyPair&) = delete;

  int master() const { return master_; }
  const std::string& slave_name() const { return slave_name_; }
  void release_slave() {
    if (slave_keepalive_ >= 0) close(slave_keepalive_);
    slave_keepalive_ = -1;
  }
  void close_master() {
    if (master_ >= 0) close(master_);
    master_ = -1;
  }

  void write_all(const std::vector<std::uint8_t>& bytes) const {
    std::size_t done = 0;
    while (done < bytes.size()) {
      const ssize_t n = ::write(master_, bytes.data() + done, bytes.size() - done);
      if (n > 0) {
        done += static_cast<std::size_t>(n);
      } else {
        pollfd p{master_, POLLOUT, 0};
        if (poll(&p, 1, 5000) <= 0) throw std::runtime_error("pty master stayed full for 5 s");
      }
    }
  }

  // Reads from the master until done(bytes) holds; throws after timeout without progress.
  template <class Done>
  std::vector<std::uint8_t> read_until(Done&& done,
                                       std::chrono::milliseconds timeout = std::chrono::seconds(5)) {
    std::vector<std::uint8_t> bytes;
    while (!done(bytes)) {
      pollfd p{master_, POLLIN, 0};
      if (poll(&p, 1, static_cast<int>(timeout.count())) <= 0) {
        throw std::runtime_error("pty master: no data within the timeout");
      }
      std::uint8_t buffer[512];
      const ssize_t n = ::read(master_, buffer, sizeof buffer);
      if (n > 0) bytes.insert(bytes.end(), buffer, buffer + n);
    }
    return bytes;
  }

 private:
  int master_ = -1;
  int slave_keepalive_ = -1;
  std::string slave_name_;
};

}  // namespace flatfloor::link::test
