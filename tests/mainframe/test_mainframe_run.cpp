// `flatfloor-mainframe run` as a process on the link: the real binary on the slave of a pty pair,
// this test as TOM-B on the master (the link library's session, TOM-B's role), and in lockstep
// also as the plant, through pipes. Real-time tests assert only what does not depend on timing
// (the hand script's words, the order of a sequence's rows); lockstep tests assert every byte of
// every tick.

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <spawn.h>
#include <sys/pidfd.h>
#include <sys/wait.h>
#include <unistd.h>

#include <fmt/format.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <deque>
#include <filesystem>
#include <numbers>
#include <optional>
#include <string>
#include <variant>
#include <vector>

#include "../link/support.hpp"  // PtyPair
#include "flatfloor/link/config.hpp"
#include "flatfloor/link/serial_framing.hpp"
#include "flatfloor/link/session.hpp"
#include "flatfloor/log/log.hpp"
#include "flatfloor/mainframe/batch.hpp"
#include "flatfloor/sim/lockstep.hpp"
#include "temp_dir.hpp"

extern char** environ;

namespace flatfloor::mainframe {
namespace {

namespace fs = std::filesystem;
using namespace std::chrono_literals;
using ::testing::HasSubstr;
using Words = std::vector<std::uint16_t>;

const fs::path source_dir = FLATFLOOR_SOURCE_DIR;
const std::string binary = FLATFLOOR_BINARY_DIR "/bin/flatfloor-mainframe";

// The binary with `args`, stdout and stderr into files; `inherit` (descriptor here, number
// there) as a launcher passes pipe ends.
class Child {
 public:
  Child(const std::vector<std::string>& args, const fs::path& dir,
        const std::vector<std::pair<int, int>>& inherit = {})
      : out_(dir / "stdout"), err_(dir / "stderr") {
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_addopen(&actions, 1, out_.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    posix_spawn_file_actions_addopen(&actions, 2, err_.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    // dup2 onto another number clears close-on-exec; onto the same one it would not. Each source
    // is first copied above every target, so that one dup2 cannot overwrite the next's source.
    std::vector<int> copies;
    for (const auto& [here, there] : inherit) {
      copies.push_back(fcntl(here, F_DUPFD_CLOEXEC, 100));
      posix_spawn_file_actions_adddup2(&actions, copies.back(), there);
    }
    std::vector<std::string> all = {binary};
    all.insert(all.end(), args.begin(), args.end());
    std::vector<char*> argv;
    for (auto& a : all) argv.push_back(a.data());
    argv.push_back(nullptr);
    const int spawned = posix_spawn(&pid_, binary.c_str(), &actions, nullptr, argv.data(), environ);
    posix_spawn_file_actions_destroy(&actions);
    for (const int copy : copies) close(copy);
    if (spawned != 0) throw std::runtime_error("cannot start " + binary);
    pidfd_ = pidfd_open(pid_, 0);
    if (pidfd_ < 0) throw std::runtime_error("pidfd_open");
  }
  ~Child() {
    if (pid_ > 0) {
      kill(pid_, SIGKILL);
      waitpid(pid_, nullptr, 0);
    }
    close(pidfd_);
  }
  Child(const Child&) = delete;
  Child& operator=(const Child&) = delete;

  // The exit status once it exits by itself; -1 (and killed) if it has not within the timeout.
  int wait(std::chrono::milliseconds timeout = 30s) {
    pollfd p{pidfd_, POLLIN, 0};
    if (poll(&p, 1, static_cast<int>(timeout.count())) != 1) return -1;
    int status = 0;
    waitpid(pid_, &status, 0);
    pid_ = -1;
    return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  }
  void signal(int number) const { kill(pid_, number); }
  std::string out() const { return tests::read_text(out_); }
  std::string err() const { return tests::read_text(err_); }

 private:
  fs::path out_, err_;
  pid_t pid_ = -1;
  int pidfd_ = -1;
};

struct Received {
  link::Message message;
  link::MessageType type;
  Words words;  // the frame's payload, as it travelled
};

// TOM-B's end of the cable: the link library's session in TOM-B's role, on the pty's master.
class FakeTomB {
 public:
  FakeTomB(link::test::PtyPair& pty, const link::LinkConfig& config)
      : pty_(pty), session_(config.hello(link::Role::tom_b)) {
    // The mainframe must not inherit the cable's far end.
    fcntl(pty_.master(), F_SETFD, FD_CLOEXEC);
  }

  void send_hello() { write(session_.hello()); }
  void send(const link::Message& message) {
    link::Frame frame;
    const auto error = session_.prepare(message, frame);
    ASSERT_FALSE(error) << error->message;
    write(frame);
  }

  // The mainframe's next message (its hellos go to the session), or nullopt after `timeout`
  // without one, or at the end of the line.
  std::optional<Received> next(std::chrono::milliseconds timeout = 10s) {
    const auto give_up = std::chrono::steady_clock::now() + timeout;
    while (queue_.empty()) {
      const auto left = std::chrono::ceil<std::chrono::milliseconds>(
          give_up - std::chrono::steady_clock::now());
      pollfd p{pty_.master(), POLLIN, 0};
      if (left.count() <= 0 || poll(&p, 1, static_cast<int>(left.count())) != 1) return std::nullopt;
      if (read_some(SIZE_MAX) == 0) return std::nullopt;
    }
    Received r = std::move(queue_.front());
    queue_.pop_front();
    return r;
  }

  // Lockstep: exactly `n` more bytes (the mainframe's done said it wrote them), then every
  // message they brought.
  std::vector<Received> take_exactly(std::uint64_t n) {
    const std::uint64_t target = rx_ + n;
    while (rx_ < target) {
      pollfd p{pty_.master(), POLLIN, 0};
      if (poll(&p, 1, 10000) != 1) {
        ADD_FAILURE() << "the mainframe's bytes did not come: " << rx_ << " of " << target;
        break;
      }
      if (read_some(target - rx_) == 0) break;
    }
    std::vector<Received> out(queue_.begin(), queue_.end());
    queue_.clear();
    return out;
  }

  const link::Session& session() const { return session_; }
  std::uint64_t tx_bytes() const { return tx_; }

 private:
  void write(const link::Frame& frame) {
    std::array<std::uint8_t, link::max_serial_bytes> bytes{};
    const std::size_t n = link::encode_serial(frame, bytes);
    pty_.write_all(std::vector<std::uint8_t>(bytes.begin(), bytes.begin() + static_cast<long>(n)));
    tx_ += n;
  }

  std::size_t read_some(std::size_t most) {
    std::array<std::uint8_t, 512> buffer{};
    const ssize_t n = ::read(pty_.master(), buffer.data(), std::min(most, buffer.size()));
    if (n <= 0) return 0;
    rx_ += static_cast<std::uint64_t>(n);
    deframer_.feed(std::span<const std::uint8_t>(buffer.data(), static_cast<std::size_t>(n)),
                   framing_, [&](std::span<const std::uint8_t> block) {
                     const auto decoded = link::decode_frame(block);
                     const auto message = session_.accept(block);
                     if (!message) return;
                     const auto payload = decoded.frame.payload();
                     queue_.push_back({*message, decoded.frame.type, Words(payload.begin(), payload.end())});
                   });
    return static_cast<std::size_t>(n);
  }

  link::test::PtyPair& pty_;
  link::Session session_;
  link::SerialDeframer deframer_;
  link::LinkCounters framing_;
  std::deque<Received> queue_;
  std::uint64_t tx_ = 0;
  std::uint64_t rx_ = 0;
};

// The plant's side of lockstep: ticks down one pipe, dones up the other.
class TestLeader {
 public:
  TestLeader() {
    if (pipe2(ticks_, O_CLOEXEC) != 0 || pipe2(dones_, O_CLOEXEC) != 0) throw std::runtime_error("pipe");
    reader_.emplace(dones_[0]);
  }
  ~TestLeader() {
    for (int fd : {ticks_[0], ticks_[1], dones_[0], dones_[1]}) {
      if (fd >= 0) close(fd);
    }
  }
  // For the child: its tick input as fd 10, its done output as fd 11.
  std::vector<std::pair<int, int>> inherit() const { return {{ticks_[0], 10}, {dones_[1], 11}}; }
  static std::vector<std::string> options(const std::string& input_key) {
    return {"--lockstep", "mainframe:10:11", "--lockstep-input", input_key};
  }
  // Once the child has its ends, this process must not hold them, or a dead child is not seen.
  void child_started() {
    close(ticks_[0]);
    close(dones_[1]);
    ticks_[0] = dones_[1] = -1;
  }

  // Tick k at (k - 1) x 100 ms with `counts`; the mainframe's link_tx from its done.
  std::uint64_t tick(std::uint64_t k, const sim::Counts& counts) {
    sim::Tick t;
    t.cycle = k;
    t.time = (k - 1) * 100ms;
    t.counts = counts;
    sim::write_line(ticks_[1], sim::format_tick(t));
    const auto [cycle, own] = sim::parse_done(reader_->read_line(10s));
    EXPECT_EQ(cycle, k);
    EXPECT_EQ(own.size(), 1u);
    return sim::count_of(own, "mainframe.link_tx");
  }
  void end() { sim::write_line(ticks_[1], "end"); }
  void close_ticks() {
    close(ticks_[1]);
    ticks_[1] = -1;
  }

 private:
  int ticks_[2] = {-1, -1};
  int dones_[2] = {-1, -1};
  std::optional<sim::LineReader> reader_;
};

Words words_of(const Command& command, const link::LinkConfig& link) {
  link::Frame frame;
  const auto error = link::encode_message(command, link.format, frame);
  EXPECT_FALSE(error) << error->message;
  const auto payload = frame.payload();
  return {payload.begin(), payload.end()};
}

// TOM-B's answer to a command: there already, in its major cycle `cycle`.
link::Telemetry at(const Command& c, std::uint32_t cycle) {
  link::Telemetry t;
  t.yaw = c.yaw;
  t.x = c.x;
  t.y = c.y;
  t.z = c.z;
  t.pitch = c.pitch;
  t.roll = c.roll;
  t.major_cycle = cycle;
  t.overruns = 2;
  t.limited = link::z_clamped;
  return t;
}

// What the mainframe logs of a telemetry frame: its values as the words carry them.
std::vector<double> logged(const link::Telemetry& t, const link::LinkConfig& link) {
  link::Frame frame;
  link::encode_message(t, link.format, frame);
  const auto d = std::get<link::Telemetry>(*link::decode_message(frame, link.format));
  return {d.yaw, d.x, d.y, d.z, d.pitch, d.roll, static_cast<double>(static_cast<int>(d.flag)),
          static_cast<double>(d.major_cycle), static_cast<double>(d.overruns),
          static_cast<double>(static_cast<int>(d.hold)), static_cast<double>(d.limited)};
}

std::vector<double> values_of(const Command& c) {
  return {c.yaw, c.x, c.y, c.z, c.pitch, c.roll, static_cast<double>(static_cast<int>(c.mode))};
}

const Command* command_in(const Received& r) { return std::get_if<Command>(&r.message); }
bool is_stop(const Received& r) { return std::holds_alternative<link::Stop>(r.message); }

class MainframeRun : public tests::TempDirTest {
 protected:
  MainframeRun() : TempDirTest("flatfloor-test-mainframe-run") {}

  void SetUp() override {
    TempDirTest::SetUp();
    // A 20 ms major cycle for both ends and OMM, so that real-time runs are short.
    link_file_ = write("link.toml", "[link]\nmajor_cycle = 0.02\n").string();
    link_ = link::load_link_config(link_file_);
    config_file_ = write("mainframe.toml",
                         tests::replaced(tests::read_text(source_dir / "config" / "mainframe.toml"),
                                         "major_cycle = 0.1 ", "major_cycle = 0.02"))
                       .string();
    log_ = (dir_ / "run.log").string();
  }

  std::vector<std::string> run_args(const std::vector<std::string>& what) const {
    std::vector<std::string> args = {"run", "--device", pty_.slave_name(), "--link-config",
                                     link_file_, "--log", log_};
    args.insert(args.end(), what.begin(), what.end());
    return args;
  }

  std::string commands_file(const std::vector<std::pair<double, Command>>& rows) {
    std::string text = "t,yaw,x,y,z,pitch,roll,mode\n";
    for (const auto& [t, c] : rows) {
      text += fmt::format("{},{},{},{},{},{},{},{}\n", t, c.yaw, c.x, c.y, c.z, c.pitch, c.roll,
                          static_cast<int>(c.mode));
    }
    return write("commands.csv", text).string();
  }

  std::vector<log::Sample> stream(const std::string& name) const {
    return log::read_stream(log_, name);
  }

  link::test::PtyPair pty_{true};
  std::string link_file_, config_file_, log_;
  link::LinkConfig link_;
};

const Command kA{std::numbers::pi / 6, 0.05, 0.0, 0.0, 0.0, 0.0, CommandMode::position};
const Command kB{-0.25, -1.5, 2.0, 0.1, 0.2, -3.0, CommandMode::position};
const Command kC{3.0, 12.5, -6.0, -0.3, -0.3, 1.0, CommandMode::position};

// A script shorter than the run: the mainframe says so (and fails), instead of a Stop that the
// other processes would report in their own, misleading words.
TEST_F(MainframeRun, AHandScriptShorterThanTheDurationEndsTheRunSayingSo) {
  const auto hand = write("hand.dat", "100000000000\n000000000000\n");
  FakeTomB tom(pty_, link_);
  tom.send_hello();
  Child mainframe(run_args({"--config", config_file_, "--hand", hand.string(), "--duration", "60"}),
                  dir_);
  std::size_t commands = 0;
  bool stopped = false;
  while (auto r = tom.next()) {
    if (const Command* c = command_in(*r)) {
      tom.send(at(*c, static_cast<std::uint32_t>(++commands)));
    } else {
      stopped = is_stop(*r);
      break;
    }
  }
  EXPECT_EQ(mainframe.wait(), 1) << mainframe.err();
  EXPECT_TRUE(stopped) << "TOM-B is still told to stop";
  EXPECT_EQ(commands, 3u);  // the initial state's row and one per word
  // Three cycles of the test link's period: the script's last row went out at the third.
  EXPECT_THAT(mainframe.err(),
              HasSubstr(fmt::format("the hand script ended at t = {} s, before the run's 60 s",
                                    3 * link_.major_cycle_ms / 1000.0)));
}

TEST_F(MainframeRun, AHandScriptFliesSimulatesCommandsOnePerCycleThenStops) {
  const auto hand = write("hand.dat",
                          "100000000000\n100000000000\n000000000010\n000000001000\n"
                          "010000000000\n000000000000\n");
  const auto rows = simulate(load_config(config_file_), read_hand_file(hand));
  FakeTomB tom(pty_, link_);
  tom.send_hello();
  Child mainframe(run_args({"--config", config_file_, "--hand", hand.string()}), dir_);

  std::vector<Words> commands;
  std::vector<link::Telemetry> answers;
  bool stopped = false;
  while (auto r = tom.next()) {
    if (const Command* c = command_in(*r)) {
      commands.push_back(r->words);
      answers.push_back(at(*c, static_cast<std::uint32_t>(answers.size() + 1)));
      tom.send(answers.back());
    } else {
      stopped = is_stop(*r);
      break;
    }
  }
  ASSERT_EQ(mainframe.wait(), 0) << mainframe.err();
  EXPECT_TRUE(stopped);
  EXPECT_EQ(tom.session().state(), link::Session::State::running);
  // Row 0 (the initial state) first, then one row per hand word, as `simulate` writes them.
  ASSERT_EQ(commands.size(), rows.size());
  for (std::size_t k = 0; k < rows.size(); ++k) {
    EXPECT_EQ(commands[k], words_of(rows[k].command, link_)) << "row " << k;
  }
  EXPECT_THAT(mainframe.out(), HasSubstr("the hand script is flown"));
  EXPECT_THAT(mainframe.out(), HasSubstr("7 commands sent"));

  const auto logged_commands = stream("mainframe.command");
  const auto states = stream("mainframe.state");
  ASSERT_EQ(logged_commands.size(), rows.size());
  ASSERT_EQ(states.size(), rows.size());
  for (std::size_t k = 0; k < rows.size(); ++k) {
    EXPECT_EQ(logged_commands[k].values, values_of(rows[k].command)) << k;
    const auto s = rows[k].state.to_array();
    EXPECT_EQ(states[k].values, std::vector<double>(s.begin(), s.end())) << k;
    EXPECT_EQ(states[k].t_ns, logged_commands[k].t_ns);
    if (k > 0) {
      EXPECT_GT(logged_commands[k].t_ns, logged_commands[k - 1].t_ns);
    }
  }
  // Each answer is read the cycle after it was sent; the last may come after the Stop's cycle.
  const auto telemetry = stream("mainframe.telemetry");
  ASSERT_GE(telemetry.size() + 1, answers.size());
  ASSERT_LE(telemetry.size(), answers.size());
  for (std::size_t k = 0; k < telemetry.size(); ++k) {
    EXPECT_EQ(telemetry[k].values, logged(answers[k], link_)) << k;
  }
}

TEST_F(MainframeRun, ASequenceSendsTheRowInForceUntilTheDurationThenStops) {
  const auto file = commands_file({{0.0, kA}, {0.1, kB}});
  FakeTomB tom(pty_, link_);
  tom.send_hello();
  Child mainframe(run_args({"--commands", file, "--duration", "0.2"}), dir_);

  std::vector<Words> commands;
  bool stopped = false;
  while (auto r = tom.next()) {
    if (const Command* c = command_in(*r)) {
      commands.push_back(r->words);
      tom.send(at(*c, static_cast<std::uint32_t>(commands.size())));
    } else {
      stopped = is_stop(*r);
      break;
    }
  }
  ASSERT_EQ(mainframe.wait(), 0) << mainframe.err();
  EXPECT_TRUE(stopped);
  EXPECT_THAT(mainframe.out(), HasSubstr("the run's 0.2 s are over"));
  // Which cycle saw which row depends on when the run started; the order and the words do not.
  const Words a = words_of(kA, link_), b = words_of(kB, link_);
  ASSERT_FALSE(commands.empty());
  ASSERT_LE(commands.size(), 10u);
  const auto first_b = std::find(commands.begin(), commands.end(), b);
  for (auto it = commands.begin(); it != first_b; ++it) EXPECT_EQ(*it, a);
  for (auto it = first_b; it != commands.end(); ++it) EXPECT_EQ(*it, b);
  const auto logged_commands = stream("mainframe.command");
  ASSERT_EQ(logged_commands.size(), commands.size());
  for (std::size_t k = 0; k < commands.size(); ++k) {
    EXPECT_EQ(logged_commands[k].values, values_of(commands[k] == a ? kA : kB));
  }
}

TEST_F(MainframeRun, MissingTelemetryIsCountedNotFatal) {
  const auto hand = write("hand.dat", "100000000000\n000000000000\n000000000000\n");
  FakeTomB tom(pty_, link_);
  tom.send_hello();
  Child mainframe(run_args({"--config", config_file_, "--hand", hand.string()}), dir_);
  std::size_t commands = 0;
  while (auto r = tom.next()) {
    if (!command_in(*r)) break;
    ++commands;
  }
  ASSERT_EQ(mainframe.wait(), 0) << mainframe.err();
  EXPECT_EQ(commands, 4u);
  // Silence counts from the cycle after the first command: three more commands and the Stop.
  EXPECT_THAT(mainframe.out(), HasSubstr("4 cycles without telemetry (longest silence 4 cycles)"));
  EXPECT_TRUE(stream("mainframe.telemetry").empty());
}

TEST_F(MainframeRun, AHardwareFailureFromTomBIsLoggedReportedAndExits4) {
  const auto file = commands_file({{0.0, kA}});
  FakeTomB tom(pty_, link_);
  tom.send_hello();
  Child mainframe(run_args({"--commands", file, "--duration", "30"}), dir_);
  const auto first = tom.next();
  ASSERT_TRUE(first && command_in(*first));
  // WAIT's failure: FLAG -1 with -99 in every position word (the codec writes them).
  link::Telemetry failure;
  failure.flag = link::ExecutiveFlag::hardware_failure;
  failure.hold = link::HoldCause::hardware_failure;
  failure.major_cycle = 7;
  tom.send(failure);
  bool stopped = false;
  while (auto r = tom.next()) {
    if ((stopped = is_stop(*r))) break;
  }
  ASSERT_EQ(mainframe.wait(), 4) << mainframe.err();
  EXPECT_TRUE(stopped);
  EXPECT_THAT(mainframe.err(), HasSubstr("TOM-B reports a hardware failure (FLAG -1, -99 telemetry) "
                                         "at t = "));
  EXPECT_THAT(mainframe.err(), HasSubstr(" s of the run (its major cycle 7), hold cause 5 (hardware "
                                         "failure)"));
  const auto telemetry = stream("mainframe.telemetry");
  ASSERT_EQ(telemetry.size(), 1u);
  EXPECT_EQ(telemetry[0].values[6], -1.0);
  EXPECT_EQ(telemetry[0].values[1], -99.0 / link_.format.scale.ul);
}

TEST_F(MainframeRun, ADisagreeingHelloIsRefusedWithWhatDiffers) {
  const auto file = commands_file({{0.0, kA}});
  link::LinkConfig other = link_;
  other.format.scale.ul = 10000;
  FakeTomB tom(pty_, other);
  tom.send_hello();
  Child mainframe(run_args({"--commands", file}), dir_);
  EXPECT_EQ(mainframe.wait(), 5);
  EXPECT_THAT(mainframe.err(), HasSubstr("TOM-B's hello disagrees: UL (words per metre) differs: "
                                         "mainframe (this end) has 1000, TOM-B (peer) has 10000"));
  // Nothing but its hello went out, and with it TOM-B refuses too.
  EXPECT_FALSE(tom.next(100ms));
  EXPECT_EQ(tom.session().state(), link::Session::State::refused);
  EXPECT_TRUE(stream("mainframe.command").empty());
  const auto sent = stream("mainframe.link_tx");
  ASSERT_EQ(sent.size(), 1u);
  EXPECT_EQ(sent[0].values, (std::vector<double>{0, 1}));
}

TEST_F(MainframeRun, WithoutTomBItHellosEveryCycleUntilTheDuration) {
  const auto file = commands_file({{0.0, kA}});
  Child mainframe(run_args({"--commands", file, "--duration", "0.1"}), dir_);
  EXPECT_EQ(mainframe.wait(), 1);
  EXPECT_THAT(mainframe.err(), HasSubstr("no hello from TOM-B within the run's 0.1 s"));
  // A hello in each cycle before 100 ms (at most five: 0, 20, .., 80 ms; fewer if deadlines
  // slipped), then the end, nothing else.
  EXPECT_THAT(mainframe.out(), HasSubstr(", 0 commands sent"));
  const auto sent = stream("mainframe.link_tx");
  ASSERT_GE(sent.size(), 1u);
  ASSERT_LE(sent.size(), 5u);
  for (std::size_t k = 0; k < sent.size(); ++k) {
    EXPECT_EQ(sent[k].values, (std::vector<double>{static_cast<double>(k), 0x01}));
  }
}

TEST_F(MainframeRun, SigtermSendsStopAndExitsCleanly) {
  const auto file = commands_file({{0.0, kA}});
  FakeTomB tom(pty_, link_);
  tom.send_hello();
  Child mainframe(run_args({"--commands", file}), dir_);
  const auto first = tom.next();
  ASSERT_TRUE(first && command_in(*first));
  mainframe.signal(SIGTERM);
  bool stopped = false;
  while (auto r = tom.next()) {
    if ((stopped = is_stop(*r))) break;
  }
  ASSERT_EQ(mainframe.wait(), 0) << mainframe.err();
  EXPECT_TRUE(stopped);
  EXPECT_THAT(mainframe.out(), HasSubstr("terminated by a signal"));
}

TEST_F(MainframeRun, LockstepSendsTheRowInForceAtEachTicksTime) {
  const auto file = commands_file({{0.0, kA}, {0.25, kB}, {0.5, kC}});
  // The plant's ticks are the clock: 100 ms apart, whatever the link's period.
  TestLeader plant;
  auto args = run_args({"--commands", file, "--duration", "0.7"});
  for (const auto& o : TestLeader::options("onboard.link_tx")) args.push_back(o);
  Child mainframe(args, dir_, plant.inherit());
  plant.child_started();
  FakeTomB tom(pty_, link_);

  std::uint64_t seen = 0;
  std::vector<std::vector<Received>> per_tick;
  for (std::uint64_t k = 1; k <= 8; ++k) {
    const std::uint64_t total = plant.tick(k, {{"onboard.link_tx", tom.tx_bytes()}});
    per_tick.push_back(tom.take_exactly(total - seen));
    seen = total;
    if (k == 1) tom.send_hello();  // TOM-B answers the hello in its own tick
    for (const auto& r : per_tick.back()) {
      if (const Command* c = command_in(r)) tom.send(at(*c, static_cast<std::uint32_t>(k)));
    }
  }
  plant.end();
  ASSERT_EQ(mainframe.wait(), 0) << mainframe.err();

  // Tick 1: the hello only. Ticks 2..7 at 0.1..0.6 s: the row in force. Tick 8, 0.7 s: Stop.
  EXPECT_TRUE(per_tick[0].empty());
  const std::vector<const Command*> expected = {&kA, &kA, &kB, &kB, &kC, &kC};
  for (std::size_t k = 0; k < expected.size(); ++k) {
    ASSERT_EQ(per_tick[k + 1].size(), 1u) << "tick " << k + 2;
    EXPECT_EQ(per_tick[k + 1][0].words, words_of(*expected[k], link_)) << "tick " << k + 2;
  }
  ASSERT_EQ(per_tick[7].size(), 1u);
  EXPECT_TRUE(is_stop(per_tick[7][0]));
  EXPECT_THAT(mainframe.out(), HasSubstr("the run's 0.7 s are over"));

  // Simulation time on every record: commands at their ticks, each answer at the next tick.
  const auto commands = stream("mainframe.command");
  ASSERT_EQ(commands.size(), expected.size());
  for (std::size_t k = 0; k < commands.size(); ++k) {
    EXPECT_EQ(commands[k].t_ns, static_cast<std::int64_t>((k + 1) * 100'000'000));
    EXPECT_EQ(commands[k].values, values_of(*expected[k]));
  }
  const auto telemetry = stream("mainframe.telemetry");
  ASSERT_EQ(telemetry.size(), expected.size());
  for (std::size_t k = 0; k < telemetry.size(); ++k) {
    EXPECT_EQ(telemetry[k].t_ns, static_cast<std::int64_t>((k + 2) * 100'000'000));
    EXPECT_EQ(telemetry[k].values, logged(at(*expected[k], static_cast<std::uint32_t>(k + 2)), link_));
  }
  // Every frame each way, with its bytes: the hello, the answer to TOM-B's, six commands, the
  // stop; TOM-B's hello and six answers.
  const auto tx = stream("mainframe.link_tx");
  ASSERT_EQ(tx.size(), 9u);
  for (std::size_t k = 0; k < tx.size(); ++k) {
    const double type = k <= 1 ? 0x01 : k == 8 ? 0x11 : 0x10;
    EXPECT_EQ(tx[k].values, (std::vector<double>{static_cast<double>(k), type})) << k;
    EXPECT_EQ(link::decode_frame(tx[k].bytes).error, link::FrameError::none);
  }
  const auto rx = stream("mainframe.link_rx");
  ASSERT_EQ(rx.size(), 7u);
  EXPECT_EQ(rx[0].values, (std::vector<double>{0, 0x01}));
  EXPECT_EQ(rx[0].t_ns, 100'000'000);
  EXPECT_EQ(rx[6].values, (std::vector<double>{6, 0x20}));
}

TEST_F(MainframeRun, LockstepAfterTheHandScriptAnswersTicksUntilEnd) {
  const auto hand = write("hand.dat", "100000000000\n000000000010\n");
  link_ = {};
  const auto config_file = (source_dir / "config" / "mainframe.toml").string();
  const auto rows = simulate(load_config(config_file), read_hand_file(hand));
  TestLeader plant;
  std::vector<std::string> args = {"run",    "--device", pty_.slave_name(), "--log",
                                   log_,     "--config", config_file,       "--hand",
                                   hand.string()};
  for (const auto& o : TestLeader::options("emu.to_ground")) args.push_back(o);
  Child mainframe(args, dir_, plant.inherit());
  plant.child_started();
  FakeTomB tom(pty_, link_);
  tom.send_hello();  // before the first tick, and counted in it

  std::uint64_t seen = 0;
  std::vector<std::vector<Received>> per_tick;
  for (std::uint64_t k = 1; k <= 7; ++k) {
    const std::uint64_t total = plant.tick(k, {{"emu.to_ground", tom.tx_bytes()}});
    per_tick.push_back(tom.take_exactly(total - seen));
    seen = total;
  }
  plant.end();
  ASSERT_EQ(mainframe.wait(), 0) << mainframe.err();
  // Tick 1 has TOM-B's hello already: rows 0..2 at ticks 1..3, Stop at tick 4, then nothing.
  for (std::size_t k = 0; k < rows.size(); ++k) {
    ASSERT_EQ(per_tick[k].size(), 1u) << "tick " << k + 1;
    EXPECT_EQ(per_tick[k][0].words, words_of(rows[k].command, link_));
  }
  ASSERT_EQ(per_tick[3].size(), 1u);
  EXPECT_TRUE(is_stop(per_tick[3][0]));
  for (std::size_t k = 4; k < per_tick.size(); ++k) EXPECT_TRUE(per_tick[k].empty()) << k + 1;
  const auto states = stream("mainframe.state");
  ASSERT_EQ(states.size(), rows.size());
  for (std::size_t k = 0; k < rows.size(); ++k) {
    EXPECT_EQ(states[k].t_ns, static_cast<std::int64_t>(k * 100'000'000));
    const auto s = rows[k].state.to_array();
    EXPECT_EQ(states[k].values, std::vector<double>(s.begin(), s.end()));
  }
}

TEST_F(MainframeRun, LockstepEndMidRunSendsStop) {
  const auto file = commands_file({{0.0, kA}});
  link_ = {};
  TestLeader plant;
  // The device as a launcher passes it: a descriptor it opened, here fd 12.
  const int line = open(pty_.slave_name().c_str(), O_RDWR | O_NOCTTY | O_CLOEXEC);
  ASSERT_GE(line, 0);
  std::vector<std::string> args = {"run", "--device", "fd:12", "--commands", file};
  for (const auto& o : TestLeader::options("onboard.link_tx")) args.push_back(o);
  auto inherit = plant.inherit();
  inherit.emplace_back(line, 12);
  Child mainframe(args, dir_, inherit);
  close(line);
  plant.child_started();
  FakeTomB tom(pty_, link_);
  tom.send_hello();
  std::uint64_t seen = 0;
  for (std::uint64_t k = 1; k <= 3; ++k) {
    const std::uint64_t total = plant.tick(k, {{"onboard.link_tx", tom.tx_bytes()}});
    for (const auto& r : tom.take_exactly(total - seen)) EXPECT_EQ(r.words, words_of(kA, link_));
    seen = total;
  }
  plant.end();
  ASSERT_EQ(mainframe.wait(), 0) << mainframe.err();
  const auto last = tom.next();
  ASSERT_TRUE(last);
  EXPECT_TRUE(is_stop(*last));
  EXPECT_THAT(mainframe.out(), HasSubstr("the plant ended the run"));
  EXPECT_THAT(mainframe.out(), HasSubstr("3 commands sent"));
}

TEST_F(MainframeRun, LockstepWithoutThePlantOrTomBIsAClearError) {
  const auto file = commands_file({{0.0, kA}});
  link_ = {};
  std::vector<std::string> args = {"run", "--device", pty_.slave_name(), "--commands", file};
  for (const auto& o : TestLeader::options("onboard.link_tx")) args.push_back(o);
  {
    TestLeader plant;
    Child mainframe(args, dir_, plant.inherit());
    plant.child_started();
    plant.tick(1, {});
    plant.close_ticks();
    EXPECT_EQ(mainframe.wait(), 1);
    EXPECT_THAT(mainframe.err(), HasSubstr("lockstep: the peer closed its pipe"));
  }
  {
    TestLeader plant;
    Child mainframe(args, dir_, plant.inherit());
    plant.child_started();
    plant.tick(1, {});
    plant.end();
    EXPECT_EQ(mainframe.wait(), 1);
    EXPECT_THAT(mainframe.err(), HasSubstr("the plant ended the run before TOM-B's hello came"));
  }
}

TEST_F(MainframeRun, BadInputIsRefusedBeforeTheDeviceOpens) {
  const auto bad = write("bad.csv", "t,yaw,x,y,z,pitch,roll,mode\n0,0,0,0,0,0,0,1\n1,0,0,0,0,0,0,9\n");
  Child mainframe({"run", "--commands", bad.string(), "--device", (dir_ / "no-such-tty").string()}, dir_);
  EXPECT_EQ(mainframe.wait(), 1);
  EXPECT_THAT(mainframe.err(), HasSubstr(bad.string() + ":3: column 8 (mode): expected 1 (position), "
                                         "0 (rate) or 2 (an ACE firing), got '9'"));
  const auto good = write("good.csv", "t,yaw,x,y,z,pitch,roll,mode\n0,0,0,0,0,0,0,1\n");
  Child missing({"run", "--commands", good.string(), "--device", (dir_ / "no-such-tty").string()}, dir_);
  EXPECT_EQ(missing.wait(), 1);
  EXPECT_THAT(missing.err(), HasSubstr("no-such-tty"));
  Child no_input({"run", "--commands", good.string(), "--device", pty_.slave_name(), "--lockstep",
                  "mainframe:10:11"},
                 dir_);
  EXPECT_NE(no_input.wait(), 0);
  EXPECT_THAT(no_input.err(), HasSubstr("--lockstep-input"));
  Child duration({"run", "--commands", good.string(), "--device", pty_.slave_name(), "--duration",
                  "nan"},
                 dir_);
  EXPECT_EQ(duration.wait(), 1);
  EXPECT_THAT(duration.err(), HasSubstr("--duration: nan s is outside (0, 1e+09] s"));
}

}  // namespace
}  // namespace flatfloor::mainframe
