// flatfloor-link-emu as a process between two pty pairs. On the real monotonic clock: frames cross
// in both directions, no earlier than the configured delay, and the counters printed at exit
// match. In lockstep, driven by the test as the plant: delays counted in ticks, an outage, the
// same bytes for the same seed, and clear errors. Every wait is a poll with a timeout; the only
// time assertion is the real-time test's causal lower bound.

#include <gtest/gtest.h>

#include <fcntl.h>
#include <poll.h>
#include <pty.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <termios.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <functional>
#include <optional>
#include <string>
#include <tuple>
#include <vector>

#include "flatfloor/link/emulator.hpp"
#include "flatfloor/link/receiver.hpp"
#include "flatfloor/link/serial_framing.hpp"
#include "flatfloor/sim/lockstep.hpp"
#include "support.hpp"
#include "temp_dir.hpp"

extern char** environ;

namespace flatfloor::link {
namespace {

using Bytes = std::vector<std::uint8_t>;
using Clock = std::chrono::steady_clock;

class EmulatorProcess {
 public:
  // `inherit`: (descriptor here, number in the emulator) pairs, as a launcher passes them.
  explicit EmulatorProcess(const std::vector<std::string>& options,
                           const std::vector<std::pair<int, int>>& inherit = {}) {
    if (pipe2(out_, O_CLOEXEC) != 0 || pipe2(err_, O_CLOEXEC) != 0) throw std::runtime_error("pipe");
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_adddup2(&actions, out_[1], 1);
    posix_spawn_file_actions_adddup2(&actions, err_[1], 2);
    for (const auto& [here, there] : inherit) {
      // dup2 onto another number clears close-on-exec; onto the same one it would not.
      if (here == there) throw std::runtime_error("inherit: pick a number not in use here");
      posix_spawn_file_actions_adddup2(&actions, here, there);
    }
    const std::string binary = FLATFLOOR_BINARY_DIR "/bin/flatfloor-link-emu";
    std::vector<std::string> args = {binary};
    args.insert(args.end(), options.begin(), options.end());
    std::vector<char*> argv;
    for (auto& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    const int spawned = posix_spawn(&pid_, binary.c_str(), &actions, nullptr, argv.data(), environ);
    posix_spawn_file_actions_destroy(&actions);
    if (spawned != 0) throw std::runtime_error("cannot start " + binary);
    close(out_[1]);
    close(err_[1]);
  }
  EmulatorProcess(const std::string& config, const std::string& ground, const std::string& vehicle)
      : EmulatorProcess({"--config", config, "--ground", ground, "--vehicle", vehicle}) {}
  ~EmulatorProcess() {
    if (pid_ > 0) {
      kill(pid_, SIGKILL);
      waitpid(pid_, nullptr, 0);
    }
    close(out_[0]);
    close(err_[0]);
  }
  // SIGTERM, then what it printed and its exit status.
  std::pair<std::string, int> stop() {
    kill(pid_, SIGTERM);
    return finish();
  }
  // Once it exits by itself: what it printed on stdout, and its exit status (-1 when it had to
  // be killed because it went quiet for 10 s without exiting).
  std::pair<std::string, int> finish() {
    std::string output = drain(out_[0]);
    errors_ = drain(err_[0]);
    int status = 0;
    waitpid(pid_, &status, 0);
    pid_ = -1;
    return {output, WIFEXITED(status) ? WEXITSTATUS(status) : -1};
  }
  // What it printed on stderr, after finish.
  const std::string& errors() const { return errors_; }

 private:
  std::string drain(int fd) {
    std::string text;
    std::array<char, 512> buffer{};
    while (true) {
      pollfd p{fd, POLLIN, 0};
      if (poll(&p, 1, 10000) <= 0) kill(pid_, SIGKILL);  // hung: the read below then sees EOF
      const ssize_t n = read(fd, buffer.data(), buffer.size());
      if (n <= 0) return text;
      text.append(buffer.data(), static_cast<std::size_t>(n));
    }
  }

  pid_t pid_ = -1;
  int out_[2] = {-1, -1};
  int err_[2] = {-1, -1};
  std::string errors_;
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

// --- Lockstep: the test is the plant (the leader) and plays the mainframe and the onboard as
// followers on the slave sides of two pty pairs; the emulator gets the masters as fd:N, as the
// launcher passes them. Everything waits on descriptors with a timeout, never on the clock.

constexpr int child_ground = 100;  // descriptor numbers in the emulator
constexpr int child_vehicle = 101;
constexpr int child_in = 102;
constexpr int child_out = 103;
constexpr std::chrono::milliseconds patience{10000};
constexpr std::chrono::nanoseconds period = std::chrono::milliseconds(100);

struct Pipe {
  int ends[2] = {-1, -1};
  Pipe() {
    if (pipe2(ends, O_CLOEXEC) != 0) throw std::runtime_error("pipe2");
  }
  ~Pipe() {
    for (int fd : ends)
      if (fd >= 0) close(fd);
  }
  int read_end() const { return ends[0]; }
  int write_end() const { return ends[1]; }
  void close_end(int i) {
    close(ends[i]);
    ends[i] = -1;
  }
};

// One serial line between the emulator (master) and a peer the test plays (slave).
class Line {
 public:
  Line() {
    if (openpty(&master_, &slave_, nullptr, nullptr, nullptr) != 0) throw std::runtime_error("openpty");
    // Raw before the first byte: the emulator sets the pair raw only when it starts.
    termios t{};
    tcgetattr(slave_, &t);
    cfmakeraw(&t);
    tcsetattr(slave_, TCSANOW, &t);
    for (int fd : {master_, slave_}) fcntl(fd, F_SETFD, FD_CLOEXEC);
    fcntl(slave_, F_SETFL, fcntl(slave_, F_GETFL) | O_NONBLOCK);
  }
  ~Line() {
    close_master();
    hang_up();
  }
  int master() const { return master_; }
  // Once the emulator holds the master, the test's copy must go (or a hang-up would not show).
  void close_master() {
    if (master_ >= 0) close(master_);
    master_ = -1;
  }
  void hang_up() {
    if (slave_ >= 0) close(slave_);
    slave_ = -1;
  }
  void write_unit(const Bytes& unit) {
    Bytes line = {0};
    line.insert(line.end(), unit.begin(), unit.end());
    line.push_back(0);
    for (std::size_t done = 0; done < line.size();) {
      const ssize_t n = ::write(slave_, line.data() + done, line.size() - done);
      if (n > 0) {
        done += static_cast<std::size_t>(n);
        continue;
      }
      if (n < 0 && errno != EAGAIN && errno != EINTR) throw std::runtime_error("the line hung up");
      pollfd p{slave_, POLLOUT, 0};
      if (poll(&p, 1, static_cast<int>(patience.count())) <= 0) throw std::runtime_error("pty full");
    }
    written_ += line.size();
  }
  // Reads until `total` bytes have come in all (the emulator's reported total); the units
  // completed meanwhile go to on_unit.
  template <class OnUnit>
  void read_to(std::uint64_t total, OnUnit&& on_unit) {
    while (read_ < total) {
      pollfd p{slave_, POLLIN, 0};
      if (poll(&p, 1, static_cast<int>(patience.count())) <= 0) {
        throw std::runtime_error("the emulator's bytes did not come");
      }
      std::array<std::uint8_t, 512> buffer{};
      const auto want = static_cast<std::size_t>(std::min<std::uint64_t>(buffer.size(), total - read_));
      const ssize_t n = ::read(slave_, buffer.data(), want);
      if (n < 0 && (errno == EAGAIN || errno == EINTR)) continue;
      if (n <= 0) throw std::runtime_error("the line hung up: the emulator exited");
      read_ += static_cast<std::uint64_t>(n);
      splitter_.feed(std::span<const std::uint8_t>(buffer.data(), static_cast<std::size_t>(n)),
                     on_unit);
    }
  }
  std::uint64_t written() const { return written_; }

 private:
  int master_ = -1;
  int slave_ = -1;
  std::uint64_t written_ = 0;
  std::uint64_t read_ = 0;
  UnitSplitter splitter_;
};

struct Arrived {
  std::uint64_t cycle;  // of the peer that read it
  Bytes unit;
  bool operator==(const Arrived&) const = default;
};

struct Trace {
  std::vector<Arrived> at_vehicle;
  std::vector<Arrived> at_ground;
  std::vector<std::uint64_t> to_vehicle;  // the emulator's totals, cycle by cycle
  std::vector<std::uint64_t> to_ground;
  std::string counters;
  int status = -1;
};

void await_done(sim::Leader& leader, std::size_t i, std::uint64_t cycle) {
  while (!leader.poll_done(i, cycle)) {
    pollfd p{leader.done_fd(i), POLLIN, 0};
    if (poll(&p, 1, static_cast<int>(patience.count())) <= 0) {
      throw std::runtime_error(leader.follower(i).name + " did not answer cycle " +
                               std::to_string(cycle));
    }
  }
}

using UnitAt = std::function<std::optional<Bytes>(std::uint64_t cycle)>;

// `cycles` major cycles of the order in docs/simulation.md: mainframe (reads what arrived,
// sends), emulator, onboard (reads what arrived, sends).
Trace run_lockstep(const std::filesystem::path& config, const std::string& seed,
                   std::uint64_t cycles, const UnitAt& uplink, const UnitAt& downlink) {
  Line ground;
  Line vehicle;
  Pipe to_mainframe, from_mainframe, to_emu, from_emu, to_onboard, from_onboard;
  EmulatorProcess emu(
      {"--config", config.string(), "--seed", seed, "--ground", "fd:" + std::to_string(child_ground),
       "--vehicle", "fd:" + std::to_string(child_vehicle), "--lockstep",
       "emu:" + std::to_string(child_in) + ":" + std::to_string(child_out),
       "--lockstep-ground-input", "mainframe.link_tx", "--lockstep-vehicle-input",
       "onboard.link_tx"},
      {{ground.master(), child_ground},
       {vehicle.master(), child_vehicle},
       {to_emu.read_end(), child_in},
       {from_emu.write_end(), child_out}});
  ground.close_master();
  vehicle.close_master();
  to_emu.close_end(0);
  from_emu.close_end(1);
  sim::Leader leader({{"mainframe", from_mainframe.read_end(), to_mainframe.write_end()},
                      {"emu", from_emu.read_end(), to_emu.write_end()},
                      {"onboard", from_onboard.read_end(), to_onboard.write_end()}});
  sim::Follower mainframe({"mainframe", to_mainframe.read_end(), from_mainframe.write_end()});
  sim::Follower onboard({"onboard", to_onboard.read_end(), from_onboard.write_end()});

  Trace trace;
  for (std::uint64_t k = 1; k <= cycles; ++k) {
    const auto t = static_cast<std::int64_t>(k) * period;
    leader.tick(0, k, t);
    const sim::Tick at_mainframe = mainframe.next(patience);
    ground.read_to(sim::count_of(at_mainframe.counts, "emu.to_ground"),
                   [&](std::span<const std::uint8_t> u) {
                     trace.at_ground.push_back({k, Bytes(u.begin(), u.end())});
                   });
    if (auto unit = uplink(k)) ground.write_unit(*unit);
    mainframe.done(k, {{"link_tx", ground.written()}});
    await_done(leader, 0, k);

    leader.tick(1, k, t);
    await_done(leader, 1, k);
    trace.to_vehicle.push_back(sim::count_of(leader.counts(), "emu.to_vehicle"));
    trace.to_ground.push_back(sim::count_of(leader.counts(), "emu.to_ground"));

    leader.tick(2, k, t);
    const sim::Tick at_onboard = onboard.next(patience);
    vehicle.read_to(sim::count_of(at_onboard.counts, "emu.to_vehicle"),
                    [&](std::span<const std::uint8_t> u) {
                      trace.at_vehicle.push_back({k, Bytes(u.begin(), u.end())});
                    });
    if (auto unit = downlink(k)) vehicle.write_unit(*unit);
    onboard.done(k, {{"link_tx", vehicle.written()}});
    await_done(leader, 2, k);
  }
  leader.end_all();
  std::tie(trace.counters, trace.status) = emu.finish();
  return trace;
}

class EmulatorLockstep : public tests::TempDirTest {
 protected:
  EmulatorLockstep() : TempDirTest("flatfloor-link") {}
};

TEST_F(EmulatorLockstep, DelaysCountInTicksAndAnOutageCutsWhatEntersInIt) {
  const auto config = write("link.toml",
                            "[emulator.uplink]\ndelay = 0.5\njitter = 0.0\nrate = 0\n"
                            "outages = [[2.0, 2.5]]\n"
                            "[emulator.downlink]\ndelay = 0.3\njitter = 0.0\nrate = 0\n");
  constexpr std::uint64_t sent = 40;
  const auto up = [](std::uint64_t k) -> std::optional<Bytes> {
    if (k > sent) return std::nullopt;
    return Bytes{0x10, static_cast<std::uint8_t>(k)};
  };
  const auto down = [](std::uint64_t k) -> std::optional<Bytes> {
    if (k > sent) return std::nullopt;
    return Bytes{0x20, static_cast<std::uint8_t>(k), 0x33};
  };
  const Trace trace = run_lockstep(config, "1", sent + 6, up, down);
  ASSERT_EQ(trace.status, 0) << trace.counters;

  // Up: written before the emulator's tick k, due 0.5 s later: read by the onboard at tick k + 5.
  // Those that entered at 2.0 .. 2.4 s (ticks 20..24) were cut; 2.5 s is past the window.
  std::vector<Arrived> expected_up;
  for (std::uint64_t k = 1; k <= sent; ++k)
    if (k < 20 || k > 24) expected_up.push_back({k + 5, *up(k)});
  EXPECT_EQ(trace.at_vehicle, expected_up);
  // Down: written after the emulator's tick k, taken in at k + 1, due 0.3 s later (tick k + 4),
  // read by the mainframe, which runs first, at tick k + 5.
  std::vector<Arrived> expected_down;
  for (std::uint64_t k = 1; k <= sent; ++k) expected_down.push_back({k + 5, *down(k)});
  EXPECT_EQ(trace.at_ground, expected_down);
  // The totals it reported are the bytes it wrote: 4 per unit up, 5 down (delimiters included).
  EXPECT_EQ(trace.to_vehicle.back(), 4 * expected_up.size());
  EXPECT_EQ(trace.to_ground.back(), 5 * sent);
  EXPECT_EQ(trace.to_vehicle[5], 4U) << "the first unit up came out at tick 6";
  EXPECT_EQ(trace.to_vehicle[4], 0U);

  EXPECT_NE(trace.counters.find(R"({"uplink": {"units": 40, "delivered": 35, "bytes": 70, "lost": 0)"),
            std::string::npos)
      << trace.counters;
  EXPECT_NE(trace.counters.find(R"("undeliverable": 0, "unwritten": 0, "cut": 5}, "downlink": )"),
            std::string::npos)
      << trace.counters;
  EXPECT_NE(trace.counters.find(R"("downlink": {"units": 40, "delivered": 40, "bytes": 120,)"),
            std::string::npos)
      << trace.counters;
}

TEST_F(EmulatorLockstep, TheSameSeedGivesTheSameBytes) {
  const auto config = write("link.toml",
                            "[emulator.uplink]\ndelay = 0.27\njitter = 0.05\nrate = 10000\n"
                            "loss = 0.1\nbit_error_rate = 0.002\nduplicate = 0.1\nreorder = 0.1\n"
                            "[emulator.downlink]\ndelay = 0.27\njitter = 0.05\nloss = 0.1\n"
                            "bit_error_rate = 0.002\n");
  // 24-byte units, none of whose bytes is 0x00, every cycle both ways.
  const auto unit = [](std::uint8_t tag) {
    return [tag](std::uint64_t k) -> std::optional<Bytes> {
      if (k > 60) return std::nullopt;
      Bytes b(24);
      for (std::size_t i = 0; i < b.size(); ++i)
        b[i] = static_cast<std::uint8_t>(1 + (tag + k * 7 + i * 13) % 255);
      return b;
    };
  };
  const Trace first = run_lockstep(config, "5", 70, unit(1), unit(2));
  const Trace again = run_lockstep(config, "5", 70, unit(1), unit(2));
  const Trace other = run_lockstep(config, "6", 70, unit(1), unit(2));
  ASSERT_EQ(first.status, 0);
  EXPECT_EQ(first.at_vehicle, again.at_vehicle);
  EXPECT_EQ(first.at_ground, again.at_ground);
  EXPECT_EQ(first.to_vehicle, again.to_vehicle);
  EXPECT_EQ(first.counters, again.counters);
  EXPECT_NE(first.at_vehicle, other.at_vehicle) << "the faults are drawn from the seed";
  // The faults were in play: some units were lost, some damaged, some arrived twice.
  EXPECT_LT(first.at_vehicle.size(), 60U * 11 / 10);
  EXPECT_EQ(first.counters.find(R"("lost": 0,)"), std::string::npos) << first.counters;
  EXPECT_EQ(first.counters.find(R"("corrupted": 0,)"), std::string::npos) << first.counters;
}

TEST_F(EmulatorLockstep, AHungUpSideIsAClearErrorNotAHang) {
  Line ground;
  Line vehicle;
  Pipe to_emu, from_emu;
  EmulatorProcess emu({"--ground", "fd:" + std::to_string(child_ground), "--vehicle",
                       "fd:" + std::to_string(child_vehicle), "--lockstep",
                       "emu:" + std::to_string(child_in) + ":" + std::to_string(child_out),
                       "--lockstep-ground-input", "mainframe.link_tx",
                       "--lockstep-vehicle-input", "onboard.link_tx"},
                      {{ground.master(), child_ground},
                       {vehicle.master(), child_vehicle},
                       {to_emu.read_end(), child_in},
                       {from_emu.write_end(), child_out}});
  ground.close_master();
  vehicle.close_master();
  to_emu.close_end(0);
  from_emu.close_end(1);
  // The mainframe says it wrote 100 bytes, and its end of the line is gone.
  ground.hang_up();
  sim::Tick tick;
  tick.cycle = 1;
  tick.time = period;
  tick.counts = {{"mainframe.link_tx", 100}};
  sim::write_line(to_emu.write_end(), sim::format_tick(tick));
  const auto [output, status] = emu.finish();
  EXPECT_EQ(status, 2);
  EXPECT_NE(emu.errors().find("lockstep cycle 1: the ground side is down (fd:100: read: "),
            std::string::npos)
      << emu.errors();
  EXPECT_NE(emu.errors().find("with 0 of the 100 bytes mainframe.link_tx reported taken in"),
            std::string::npos)
      << emu.errors();
}

TEST(EmulatorCli, LockstepOptionsAreChecked) {
  const auto run = [](const std::vector<std::string>& options) {
    EmulatorProcess emu(options);
    auto [output, status] = emu.finish();
    return std::make_pair(status, emu.errors());
  };
  const std::vector<std::string> lines = {"--ground", "/dev/null", "--vehicle", "/dev/null"};
  const auto with = [&](std::vector<std::string> more) {
    more.insert(more.begin(), lines.begin(), lines.end());
    return more;
  };
  auto [status, errors] = run(with({"--lockstep", "emu:3:4"}));
  EXPECT_NE(status, 0);
  EXPECT_NE(errors.find("--lockstep requires --lockstep-ground-input"), std::string::npos) << errors;
  std::tie(status, errors) = run(with({"--lockstep-ground-input", "mainframe.link_tx"}));
  EXPECT_NE(status, 0);
  EXPECT_NE(errors.find("requires --lockstep"), std::string::npos) << errors;
  std::tie(status, errors) = run(with({"--lockstep", "emu:3:4", "--lockstep-ground-input", "a.b",
                                       "--lockstep-vehicle-input", "c.d", "--duration", "5"}));
  EXPECT_NE(status, 0);
  EXPECT_NE(errors.find("--duration excludes --lockstep"), std::string::npos) << errors;
  std::tie(status, errors) = run(with({"--lockstep", "emu:3:4", "--lockstep-ground-input",
                                       "mainframe", "--lockstep-vehicle-input", "c.d"}));
  EXPECT_EQ(status, 2);
  EXPECT_NE(errors.find("--lockstep-ground-input 'mainframe': expected a peer's total as NAME.PORT"),
            std::string::npos)
      << errors;
  std::tie(status, errors) = run(with({"--lockstep", "emu:x:4", "--lockstep-ground-input", "a.b",
                                       "--lockstep-vehicle-input", "c.d"}));
  EXPECT_EQ(status, 2);
  EXPECT_NE(errors.find("--lockstep emu:x:4"), std::string::npos) << errors;
  std::tie(status, errors) = run({"--ground", "fd:999", "--vehicle", "/dev/null"});
  EXPECT_EQ(status, 2);
  EXPECT_NE(errors.find("serial.device = \"fd:999\": descriptor 999 is not open"), std::string::npos)
      << errors;
}

}  // namespace
}  // namespace flatfloor::link
