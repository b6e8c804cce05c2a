// The termios transport through pty pairs: raw mode passes every byte value, a hang-up puts the link
// down, and it comes up again on the device's return; an inherited descriptor (fd:N) is taken up
// once and stays down after a hang-up. Every wait is a poll with a timeout.

#include <gtest/gtest.h>

#include <fcntl.h>
#include <poll.h>
#include <pty.h>
#include <unistd.h>

#include <array>
#include <filesystem>
#include <fstream>
#include <memory>
#include <numeric>
#include <stdexcept>
#include <vector>

#include "flatfloor/link/serial_port.hpp"
#include "support.hpp"

namespace flatfloor::link {
namespace {

using Bytes = std::vector<std::uint8_t>;

Bytes all_byte_values() {
  Bytes b(256);
  std::iota(b.begin(), b.end(), std::uint8_t{0});
  return b;
}

Bytes read_from_port(SerialPort& port, std::size_t count) {
  Bytes got;
  std::array<std::uint8_t, 512> buffer{};
  while (got.size() < count && port.wait_readable(5000)) {
    const std::size_t n = port.read(buffer);
    if (!port.up()) break;
    got.insert(got.end(), buffer.begin(), buffer.begin() + static_cast<long>(n));
  }
  return got;
}

TEST(SerialPort, RawModePassesEveryByteValueBothWays) {
  test::PtyPair pty;
  SerialPort port(SerialConfig{pty.slave_name(), 9600, 8, Parity::none, 1});
  ASSERT_TRUE(port.reopen()) << port.last_error();
  // Cooked mode would turn 0x0A into 0x0D 0x0A on output, eat 0x03 and 0x7F on input, and so on.
  const Bytes bytes = all_byte_values();
  ASSERT_TRUE(port.write(bytes));
  EXPECT_EQ(pty.read_until([&](const Bytes& b) { return b.size() >= bytes.size(); }), bytes);
  pty.write_all(bytes);
  EXPECT_EQ(read_from_port(port, bytes.size()), bytes);
}

TEST(SerialPort, OtherLineSettingsOpen) {
  test::PtyPair pty;
  SerialPort port(SerialConfig{pty.slave_name(), 115200, 7, Parity::even, 2});
  EXPECT_TRUE(port.reopen()) << port.last_error();
  SerialPort odd(SerialConfig{pty.slave_name(), 1200, 5, Parity::odd, 1});
  EXPECT_TRUE(odd.reopen()) << odd.last_error();
}

TEST(SerialPort, HangUpPutsTheLinkDownAndTheDeviceComesBack) {
  const std::filesystem::path link =
      std::filesystem::temp_directory_path() / ("flatfloor-serial-" + std::to_string(getpid()));
  std::filesystem::remove(link);
  auto first = std::make_unique<test::PtyPair>();
  std::filesystem::create_symlink(first->slave_name(), link);
  SerialPort port(SerialConfig{link.string()});
  ASSERT_TRUE(port.reopen()) << port.last_error();
  first->release_slave();
  first->close_master();  // the cable is pulled
  ASSERT_TRUE(port.wait_readable(5000)) << "a hang-up must wake the reader";
  std::array<std::uint8_t, 16> buffer{};
  EXPECT_EQ(port.read(buffer), 0U);
  EXPECT_FALSE(port.up());
  EXPECT_EQ(port.disconnects(), 1U);
  EXPECT_NE(port.last_error().find("read"), std::string::npos) << port.last_error();
  const Bytes b = {0x00, 0x01};
  EXPECT_FALSE(port.write(b)) << "no writes while down";
  first.reset();
  EXPECT_FALSE(port.reopen()) << "the device is gone";
  EXPECT_NE(port.last_error().find("open"), std::string::npos) << port.last_error();
  // The device returns (a new pty behind the same name).
  test::PtyPair second;
  std::filesystem::remove(link);
  std::filesystem::create_symlink(second.slave_name(), link);
  ASSERT_TRUE(port.reopen()) << port.last_error();
  EXPECT_TRUE(port.up());
  ASSERT_TRUE(port.write(b));
  EXPECT_EQ(second.read_until([&](const Bytes& got) { return got.size() >= b.size(); }), b);
  std::filesystem::remove(link);
}

TEST(SerialPort, NotATerminalIsAClearError) {
  const std::filesystem::path file =
      std::filesystem::temp_directory_path() / ("flatfloor-notatty-" + std::to_string(getpid()));
  { std::ofstream(file) << "x"; }
  SerialPort port(SerialConfig{file.string()});
  EXPECT_FALSE(port.reopen());
  EXPECT_NE(port.last_error().find("not a terminal"), std::string::npos) << port.last_error();
  EXPECT_FALSE(port.up());
  std::filesystem::remove(file);
}

// fd:N, as the simulation's launcher passes the master side of a pty pair it made: the test
// holds the slave, the far end of the cable.
struct InheritedPty {
  int master = -1;
  int slave = -1;
  InheritedPty() {
    if (openpty(&master, &slave, nullptr, nullptr, nullptr) != 0) {
      throw std::runtime_error("openpty failed");
    }
  }
  ~InheritedPty() {
    // The port owns the master once it took it up; closing it twice would hit a reused number.
    if (slave >= 0) close(slave);
  }
  std::string device() const { return "fd:" + std::to_string(master); }
};

Bytes read_fd(int fd, std::size_t count) {
  Bytes got;
  while (got.size() < count) {
    pollfd p{fd, POLLIN, 0};
    if (poll(&p, 1, 5000) <= 0) break;
    std::array<std::uint8_t, 512> buffer{};
    const ssize_t n = ::read(fd, buffer.data(), buffer.size());
    if (n <= 0) break;
    got.insert(got.end(), buffer.begin(), buffer.begin() + n);
  }
  return got;
}

TEST(SerialPort, AnInheritedDescriptorIsSetRawAndNonBlockingOnce) {
  InheritedPty pty;
  SerialPort port(SerialConfig{pty.device()});
  EXPECT_FALSE(port.up()) << "taken up by reopen, not by the constructor";
  ASSERT_TRUE(port.reopen()) << port.last_error();
  EXPECT_EQ(port.fd(), pty.master);
  EXPECT_NE(fcntl(pty.master, F_GETFL) & O_NONBLOCK, 0);
  EXPECT_NE(fcntl(pty.master, F_GETFD) & FD_CLOEXEC, 0) << "not passed on to this process's children";
  ASSERT_TRUE(port.reopen()) << "while up, reopen leaves it be";
  EXPECT_EQ(port.fd(), pty.master);
  // Raw both ways: the pair's one termios was set through the master.
  const Bytes bytes = all_byte_values();
  ASSERT_TRUE(port.write(bytes));
  EXPECT_EQ(read_fd(pty.slave, bytes.size()), bytes);
  ASSERT_EQ(::write(pty.slave, bytes.data(), bytes.size()), static_cast<ssize_t>(bytes.size()));
  EXPECT_EQ(read_from_port(port, bytes.size()), bytes);
}

TEST(SerialPort, AnInheritedDescriptorStaysDownAfterAHangUp) {
  InheritedPty pty;
  SerialPort port(SerialConfig{pty.device()});
  ASSERT_TRUE(port.reopen()) << port.last_error();
  close(pty.slave);  // the far end exits
  pty.slave = -1;
  ASSERT_TRUE(port.wait_readable(5000)) << "a hang-up must wake the reader";
  std::array<std::uint8_t, 16> buffer{};
  EXPECT_EQ(port.read(buffer), 0U);
  EXPECT_FALSE(port.up());
  EXPECT_EQ(port.disconnects(), 1U);
  EXPECT_FALSE(port.reopen());
  EXPECT_FALSE(port.up());
  const std::string& why = port.last_error();
  EXPECT_NE(why.find(pty.device() + ": read"), std::string::npos) << why;
  EXPECT_NE(why.find("stays down"), std::string::npos) << why;
  EXPECT_FALSE(port.reopen()) << "and again";
  EXPECT_EQ(port.disconnects(), 1U);
}

TEST(SerialPort, AnInheritedDescriptorThatIsNotATerminalIsAClearError) {
  int ends[2] = {-1, -1};
  ASSERT_EQ(pipe(ends), 0);
  SerialPort port(SerialConfig{"fd:" + std::to_string(ends[0])});
  EXPECT_FALSE(port.reopen());
  EXPECT_NE(port.last_error().find("not a terminal"), std::string::npos) << port.last_error();
  EXPECT_FALSE(port.reopen());
  close(ends[1]);
}

TEST(SerialPort, InheritedDescriptorIsTheNOfFdN) {
  EXPECT_EQ(inherited_descriptor("fd:0"), 0);
  EXPECT_EQ(inherited_descriptor("fd:17"), 17);
  for (const char* other : {"/dev/ttyS1", "", "fd:", "fd:-1", "fd:x", "fd:3x", "fd: 3", "fd:+3",
                            "fd:99999999999999", "FD:3"})
    EXPECT_EQ(inherited_descriptor(other), std::nullopt) << other;
}

TEST(SerialPort, FdDevicesAreChecked) {
  for (const std::string device : {"fd:", "fd:-1", "fd:x", "fd:3x", "fd: 3", "fd:+3",
                                   "fd:99999999999999"}) {
    try {
      SerialPort port(SerialConfig{device});
      ADD_FAILURE() << device << " accepted";
    } catch (const std::invalid_argument& e) {
      const std::string what = e.what();
      EXPECT_NE(what.find("serial.device = \"" + device + "\""), std::string::npos) << what;
      EXPECT_NE(what.find("expected fd:N with N a non-negative integer"), std::string::npos) << what;
    }
  }
  const int closed = dup(0);
  ASSERT_GE(closed, 0);
  close(closed);
  try {
    SerialPort port(SerialConfig{"fd:" + std::to_string(closed)});
    ADD_FAILURE() << "a closed descriptor accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("is not open"), std::string::npos) << e.what();
  }
}

TEST(SerialPort, ConfigurationIsCheckedUpFront) {
  EXPECT_THROW(SerialPort(SerialConfig{""}), std::invalid_argument);
  EXPECT_THROW(SerialPort(SerialConfig{"/dev/null", 12345}), std::invalid_argument);
  EXPECT_THROW(SerialPort(SerialConfig{"/dev/null", 9600, 9}), std::invalid_argument);
  EXPECT_THROW(SerialPort(SerialConfig{"/dev/null", 9600, 8, Parity::none, 3}),
               std::invalid_argument);
  try {
    SerialPort(SerialConfig{"/dev/null", 12345});
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("serial.baud = 12345"), std::string::npos);
  }
  EXPECT_EQ(baud_constant(115200), static_cast<unsigned>(B115200));
  EXPECT_EQ(baud_constant(1234), 0U);
}

}  // namespace
}  // namespace flatfloor::link
