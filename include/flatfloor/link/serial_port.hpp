#pragma once
// The serial transport: a POSIX terminal device in raw mode (cfmakeraw: in cooked mode a tty, and a
// pty most of all, would eat or rewrite binary bytes such as 0x00, 0x03, 0x0A, 0x7F), non-blocking.
// EOF or EIO (cable pulled, the far end of a pty closed) puts the link down; it comes up again when
// reopen succeeds, which the owner retries at its own pace.

#include <cstddef>
#include <cstdint>
#include <span>
#include <string>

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

class SerialPort {
 public:
  // Does not open: call reopen. The configuration is checked here (throws std::invalid_argument
  // naming the field and what was expected).
  explicit SerialPort(SerialConfig config);
  ~SerialPort();
  SerialPort(const SerialPort&) = delete;
  SerialPort& operator=(const SerialPort&) = delete;

  // Opens (or opens again) the device and sets it raw; false with last_error() when it cannot.
  bool reopen();
  bool up() const { return fd_ >= 0; }

  // Reads what is waiting, never blocks; 0 when nothing is. EOF or EIO closes the port (down).
  std::size_t read(std::span<std::uint8_t> out);
  // Writes all bytes, waiting at most timeout_ms for the device to accept them; false when the
  // port is or goes down, or the device stays full (then part of a frame may have gone out: the
  // receiver drops it at the next delimiter, and the next frame's leading 0x00 starts clean).
  bool write(std::span<const std::uint8_t> bytes, int timeout_ms = 100);
  // Waits for input at most timeout_ms; true when read has something (or the line went down).
  bool wait_readable(int timeout_ms) const;

  int fd() const { return fd_; }
  const std::string& last_error() const { return last_error_; }
  std::uint64_t disconnects() const { return disconnects_; }

 private:
  void go_down(const char* why, int error);

  SerialConfig config_;
  int fd_ = -1;
  std::string last_error_;
  std::uint64_t disconnects_ = 0;
};

}  // namespace flatfloor::link
