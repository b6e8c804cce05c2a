// flatfloor-link-emu as a process between two pty pairs, on the real monotonic clock: frames cross
// in both directions, no earlier than the configured delay, and the counters printed at exit match.
// Every wait is a poll with a timeout; the only time assertion is the causal lower bound.

#include <gtest/gtest.h>

#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>

#include <array>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "flatfloor/link/receiver.hpp"
#include "flatfloor/link/serial_framing.hpp"
#include "support.hpp"

extern char** environ;

namespace flatfloor::link {
namespace {

using Bytes = std::vector<std::uint8_t>;
using Clock = std::chrono::steady_clock;

class EmulatorProcess {
 public:
  EmulatorProcess(const std::string& config, const std::string& ground, const std::string& vehicle) {
    if (pipe(out_) != 0) throw std::runtime_error("pipe");
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_adddup2(&actions, out_[1], 1);
    posix_spawn_file_actions_addclose(&actions, out_[0]);
    const std::string binary = FLATFLOOR_BINARY_DIR "/bin/flatfloor-link-emu";
    std::vector<std::string> args = {binary, "--config", config, "--ground", ground,
                                     "--vehicle", vehicle};
    std::vector<char*> argv;
    for (auto& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    if (posix_spawn(&pid_, binary.c_str(), &actions, nullptr, argv.data(), environ) != 0) {
      throw std::runtime_error("cannot start " + binary);
    }
    posix_spawn_file_actions_destroy(&actions);
    close(out_[1]);
  }
  ~EmulatorProcess() {
    if (pid_ > 0) {
      kill(pid_, SIGKILL);
      waitpid(pid_, nullptr, 0);
    }
    close(out_[0]);
  }
  // SIGTERM, then what it printed and its exit status.
  std::pair<std::string, int> stop() {
    kill(pid_, SIGTERM);
    std::string output;
    std::array<char, 512> buffer{};
    ssize_t n = 0;
    while ((n = read(out_[0], buffer.data(), buffer.size())) > 0) output.append(buffer.data(), n);
    int status = 0;
    waitpid(pid_, &status, 0);
    pid_ = -1;
    return {output, WIFEXITED(status) ? WEXITSTATUS(status) : -1};
  }

 private:
  pid_t pid_ = -1;
  int out_[2] = {-1, -1};
};

Bytes serial(const Frame& frame) {
  std::array<std::uint8_t, max_serial_bytes> out{};
  return Bytes(out.begin(), out.begin() + static_cast<long>(encode_serial(frame, out)));
}

// Reads from a pty master until `count` frames were accepted (or throws at the timeout). The
// bytes so far are parsed afresh each time: simple, and there are few of them.
std::vector<Received> receive(test::PtyPair& pty, Direction direction, std::size_t count) {
  std::vector<Received> got;
  pty.read_until(
      [&](const Bytes& bytes) {
        got.clear();
        SerialDeframer deframer;
        Receiver receiver(MessageFormat{}, direction);
        deframer.feed(bytes, receiver.counters(), [&](std::span<const std::uint8_t> b) {
          if (auto r = receiver.accept(b)) got.push_back(*r);
        });
        return got.size() >= count;
      },
      std::chrono::seconds(10));
  return got;
}

TEST(EmulatorProcess, RelaysBothWaysAfterTheDelayAndReportsCounters) {
  const auto config = std::filesystem::temp_directory_path() /
                      ("flatfloor-emu-" + std::to_string(getpid()) + ".toml");
  std::ofstream(config) << "[emulator.uplink]\ndelay = 0.2\njitter = 0.0\n"
                           "[emulator.downlink]\ndelay = 0.1\njitter = 0.0\n";
  test::PtyPair ground(true);
  test::PtyPair vehicle(true);
  EmulatorProcess emu(config.string(), ground.slave_name(), vehicle.slave_name());

  const MessageFormat format{};
  Sender mainframe(format);
  Bytes uplink;
  for (int i = 0; i < 10; ++i) {
    Frame f;
    ASSERT_FALSE(mainframe.prepare(Command{0.1 * i, 1.0, 2.0, 0.3, 0.0, 0.0, CommandMode::position}, f));
    const Bytes b = serial(f);
    uplink.insert(uplink.end(), b.begin(), b.end());
  }
  const Clock::time_point sent = Clock::now();
  ground.write_all(uplink);
  const auto commands = receive(vehicle, Direction::uplink, 10);
  const auto latency = Clock::now() - sent;
  EXPECT_GE(latency, std::chrono::milliseconds(200)) << "nothing crosses before the delay";
  ASSERT_EQ(commands.size(), 10U);
  for (std::size_t i = 0; i < commands.size(); ++i) EXPECT_EQ(commands[i].frame.seq, i);
  EXPECT_DOUBLE_EQ(std::get<Command>(commands[9].message).yaw, 0.9);

  Sender onboard(format);
  Frame t;
  ASSERT_FALSE(onboard.prepare(Telemetry{}, t));
  vehicle.write_all(serial(t));
  const auto telemetry = receive(ground, Direction::downlink, 1);
  ASSERT_EQ(telemetry.size(), 1U);
  EXPECT_TRUE(std::holds_alternative<Telemetry>(telemetry[0].message));

  const auto [output, status] = emu.stop();
  EXPECT_EQ(status, 0);
  EXPECT_NE(output.find(R"({"uplink": {"units": 10, "delivered": 10, "bytes": 230, "lost": 0)"),
            std::string::npos)
      << output;
  // The telemetry frame's 48 bytes plus COBS's code byte, between the delimiters.
  EXPECT_NE(output.find(R"("downlink": {"units": 1, "delivered": 1, "bytes": 49,)"), std::string::npos)
      << output;
  std::filesystem::remove(config);
}

}  // namespace
}  // namespace flatfloor::link
