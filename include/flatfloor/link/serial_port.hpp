#pragma once
// The serial transport: a POSIX terminal device in raw mode (cfmakeraw: in cooked mode a tty, and a
// pty most of all, would eat or rewrite binary bytes such as 0x00, 0x03, 0x0A, 0x7F), non-blocking.
// EOF or EIO (cable pulled, the far end of a pty closed) puts the link down; it comes up again when
// reopen succeeds, which the owner retries at its own pace.
//
// The device "fd:N" is descriptor N, inherited from the process that started this one (the
// simulation's launcher passes the master side of each pty pair it made, docs/simulation.md):
// reopen sets it raw and non-blocking the first time; once it has gone down it stays down, since
// nothing can open it again, and last_error says so.

#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>

namespace flatfloor::link {

enum class Parity { none, even, odd };

struct SerialConfig {
  std::string device;
  int baud = 115200;
  int data_bits = 8;
  Parity parity = Parity::none;
  int stop_bits = 1;
};

// The termios speed constant for a baud rate; 0 when the rate has none.
unsigned baud_constant(int baud);

// N of a device "fd:N" (N a non-negative integer); nullopt for anything else.
std::optional<int> inherited_descriptor(std::string_view device);

class SerialPort {
 public:
  // Does not open: call reopen. The configuration is checked here (throws std::invalid_argument
  // naming the field and what was expected), for fd:N also that N is an open descriptor.
  explicit SerialPort(SerialConfig config);
  ~SerialPort();
  SerialPort(const SerialPort&) = delete;
  SerialPort& operator=(const SerialPort&) = delete;

  // Opens (or opens again) the device and sets it raw; false with last_error() when it cannot.
  // On fd:N: true while the descriptor is up (set raw once), false for good once it went down.
  bool reopen();
  bool up() const { return fd_ >= 0; }

  // Reads what is waiting, never blocks; 0 when nothing is. EOF or EIO closes the port (down).
  std::size_t read(std::span<std::uint8_t> out);
  // Writes all bytes, waiting at most timeout_ms for the device to accept them; false when the
  // port is or goes down, or the device stays full (then part of a frame may have gone out: the
  // receiver drops it at the next delimiter, and the next frame's leading 0x00 starts clean).
  bool write(std::span<const std::uint8_t> bytes, int timeout_ms = 100);
  // Writes what the device takes now, without waiting; the number of bytes written (fewer when
  // it is full or goes down). For a relay that must not stall and must count what went out.
  std::size_t write_now(std::span<const std::uint8_t> bytes);
  // Waits for input at most timeout_ms; true when read has something (or the line went down).
  bool wait_readable(int timeout_ms) const;

  int fd() const { return fd_; }
  const std::string& last_error() const { return last_error_; }
  std::uint64_t disconnects() const { return disconnects_; }

 private:
  void go_down(const char* why, int error);
  bool set_line();  // raw mode and the line settings on fd_

  SerialConfig config_;
  int inherited_ = -1;  // N of fd:N; -1 for a path
  bool inherited_used_ = false;  // fd:N was taken up; after it goes down it is gone
  int fd_ = -1;
  std::string last_error_;
  std::uint64_t disconnects_ = 0;
};

}  // namespace flatfloor::link
