// flatfloor-onboard's core in-process: run_onboard on a pty link, the test acting as the
// mainframe, the in-process fake devices, and the lockstep clock so that every cycle happens when
// the test says. The hello exchange, commands in and telemetry out, the watchdog's safe hold when
// commands stop and control when they resume, stop, abort, hardware failure, refusal.
#include "flatfloor/onboard/runner.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <poll.h>
#include <sys/ioctl.h>
#include <sys/resource.h>

#include <csignal>
#include <filesystem>
#include <array>
#include <deque>
#include <future>
#include <memory>
#include <sstream>
#include <variant>
#include <vector>

#include "../link/support.hpp"
#include "fakes.hpp"
#include "flatfloor/log/log.hpp"
#include "flatfloor/onboard/device_log.hpp"
#include "flatfloor/can/loopback.hpp"
#include "flatfloor/link/serial_framing.hpp"
#include "flatfloor/link/session.hpp"
#include "flatfloor/onboard/lockstep_clock.hpp"
#include "flatfloor/onboard/realtime.hpp"
#include "simple_vehicle.hpp"

namespace flatfloor::onboard {
namespace {

using namespace std::chrono_literals;
using ::testing::HasSubstr;
using testing::FakeVehicle;
using testing::Journal;
using testing::simple_vehicle;

const Journal safe_outputs{"all_off", "dacs"};
constexpr auto patience = 5s;

// The simple vehicle's link: its 1 s major cycle, the default UL and UA.
link::LinkConfig simple_link() {
  link::LinkConfig c;
  c.major_cycle_ms = 1000;
  return c;
}

// The mainframe's end of the pty, with its own session.
class Mainframe {
 public:
  Mainframe(link::test::PtyPair& pty, const link::LinkConfig& config)
      : pty_(pty), session_(config.hello(link::Role::mainframe)) {
    // A second descriptor on the device only to see how much input waits in its queue.
    probe_ = ::open(pty.slave_name().c_str(), O_RDONLY | O_NOCTTY | O_NONBLOCK);
  }
  ~Mainframe() { ::close(probe_); }
  Mainframe(const Mainframe&) = delete;
  Mainframe& operator=(const Mainframe&) = delete;

  void send_hello() { write(session_.hello()); }
  void send(const link::Message& message) {
    link::Frame frame;
    ASSERT_FALSE(session_.prepare(message, frame));
    write(frame);
  }
  // Until TOM-B's hello has come; true if it agrees.
  bool wait_for_hello() {
    while (session_.state() == link::Session::State::waiting_for_hello) {
      if (!read_some()) return false;
    }
    return session_.state() == link::Session::State::running;
  }
  std::optional<link::Telemetry> next_telemetry() {
    while (inbox_.empty()) {
      if (!read_some()) return std::nullopt;
    }
    const auto message = inbox_.front();
    inbox_.pop_front();
    const auto* telemetry = std::get_if<link::Telemetry>(&message);
    if (telemetry == nullptr) return std::nullopt;
    return *telemetry;
  }

 private:
  // TOM-B reads only when its clock moves: the bytes must be in the device's input queue first.
  void write(const link::Frame& frame) {
    std::array<std::uint8_t, link::max_serial_bytes> bytes{};
    const std::size_t n = link::encode_serial(frame, bytes);
    pty_.write_all({bytes.begin(), bytes.begin() + static_cast<long>(n)});
    const auto end = std::chrono::steady_clock::now() + patience;
    int queued = 0;
    while (ioctl(probe_, FIONREAD, &queued) == 0 && static_cast<std::size_t>(queued) < n &&
           std::chrono::steady_clock::now() < end) {
      pollfd p{probe_, POLLIN, 0};
      poll(&p, 1, 1);
    }
    ASSERT_GE(static_cast<std::size_t>(queued), n) << "the frame never reached the device";
  }
  bool read_some() {
    pollfd p{pty_.master(), POLLIN, 0};
    if (poll(&p, 1, static_cast<int>(std::chrono::milliseconds(patience).count())) <= 0) {
      return false;
    }
    std::array<std::uint8_t, 512> buffer{};
    const ssize_t n = ::read(pty_.master(), buffer.data(), buffer.size());
    if (n <= 0) return false;
    deframer_.feed(std::span<const std::uint8_t>(buffer.data(), static_cast<std::size_t>(n)),
                   counters_, [&](std::span<const std::uint8_t> block) {
                     if (auto message = session_.accept(block)) inbox_.push_back(*message);
                   });
    return true;
  }

  link::test::PtyPair& pty_;
  link::Session session_;
  link::SerialDeframer deframer_;
  link::LinkCounters counters_;
  std::deque<link::Message> inbox_;
  int probe_ = -1;
};

Command position_x(double value) {
  Command c;
  c.x = value;
  return c;
}

// Stands for the CAN drivers' SYNC and collect: it has to come before the executive's cycle.
class JournalledCycleStart final : public CycleStart {
 public:
  explicit JournalledCycleStart(Journal& journal) : journal_(journal) {}
  void begin_cycle() override { journal_.push_back("begin_cycle"); }

 private:
  Journal& journal_;
};

class OnboardRunner : public ::testing::Test {
 protected:
  explicit OnboardRunner(link::LinkConfig mainframe_link = simple_link())
      : mainframe_(pty_, mainframe_link) {
    fake_.navigation.fix = {0.0, -0.2, 0.0};
  }
  ~OnboardRunner() override {
    if (result_.valid()) {
      terminate_ = true;
      clock_.release();
      result_.wait();
    }
  }

  void start() {
    transport_ = std::make_unique<SerialTransport>(link::SerialConfig{pty_.slave_name()}, 10ms);
    result_ = std::async(std::launch::async, [this] {
      return run_onboard(RunContext{vehicle_, link_, *transport_,
                                    driven_ != nullptr ? *driven_ : fake_.devices, clock_,
                                    &terminate_, log_, cycle_start_, recorder_});
    });
  }
  // Lets the executive's clock run one major cycle and waits until the cycle is over; then the
  // fakes may be read and the journal cleared.
  void tick() {
    now_ += std::chrono::seconds(1);
    fake_.journal.clear();
    clock_.advance_to(now_);
  }
  link::Telemetry cycle() {
    tick();
    const auto telemetry = mainframe_.next_telemetry();
    EXPECT_TRUE(clock_.wait_until_idle(patience));
    EXPECT_TRUE(telemetry) << "no telemetry";
    return telemetry.value_or(link::Telemetry{});
  }
  RunResult last_cycle() {
    tick();
    EXPECT_EQ(result_.wait_for(patience), std::future_status::ready) << "still running";
    return result_.get();
  }
  void hello() {
    start();
    ASSERT_TRUE(mainframe_.wait_for_hello());
    ASSERT_TRUE(clock_.wait_until_idle(patience));
    mainframe_.send_hello();
  }

  VehicleConfig vehicle_ = simple_vehicle();
  link::LinkConfig link_ = simple_link();
  link::test::PtyPair pty_;
  Mainframe mainframe_;
  FakeVehicle fake_;
  JournalledCycleStart journalled_start_{fake_.journal};
  LockstepClock clock_;
  std::chrono::nanoseconds now_{0};
  std::atomic<bool> terminate_{false};
  std::ostringstream log_;
  CycleStart* cycle_start_ = nullptr;
  CommandRecorder* recorder_ = nullptr;
  Devices* driven_ = nullptr;  // instead of the fakes, e.g. the device log over them
  std::unique_ptr<SerialTransport> transport_;
  std::future<RunResult> result_;
};

TEST_F(OnboardRunner, CommandsInTelemetryOutWatchdogHoldResumeAndStop) {
  start();
  ASSERT_TRUE(mainframe_.wait_for_hello());
  ASSERT_TRUE(clock_.wait_until_idle(patience));
  EXPECT_EQ(fake_.journal, safe_outputs);  // GOHOME before anything else
  mainframe_.send_hello();

  // Before the first command: telemetry of where TOM-B is, every actuator safe.
  auto t = cycle();
  EXPECT_EQ(t.flag, link::ExecutiveFlag::ok);
  EXPECT_EQ(t.major_cycle, 1u);
  EXPECT_DOUBLE_EQ(t.x, 0.0);
  EXPECT_DOUBLE_EQ(t.y, -0.2);
  EXPECT_EQ(fake_.journal, safe_outputs);

  // 0.15 m along x from rest: channels 1 and 3 for 100 counts (test_onboard_executive's case).
  mainframe_.send(Command{0.0, 0.15, -0.2, 0.0, 0.0, 0.0, CommandMode::position});
  t = cycle();
  EXPECT_EQ(t.major_cycle, 2u);
  EXPECT_EQ(fake_.journal, (Journal{"load", "dacs"}));
  JetBuffer fired{};
  fired[0] = 100;
  fired[2] = 100;
  EXPECT_EQ(fake_.counters.remaining, fired);

  // Silence: K = 3, so two more cycles of control on the last command and the third is a hold.
  cycle();
  EXPECT_NE(fake_.journal, safe_outputs);
  cycle();
  EXPECT_NE(fake_.journal, safe_outputs);
  t = cycle();
  EXPECT_EQ(fake_.journal, safe_outputs);
  EXPECT_EQ(t.major_cycle, 5u);

  // Back: control again from the first command on.
  mainframe_.send(Command{0.0, 0.15, -0.2, 0.0, 0.0, 0.0, CommandMode::position});
  t = cycle();
  EXPECT_EQ(fake_.journal, (Journal{"load", "dacs"}));
  EXPECT_EQ(t.overruns, 0u);
  // The mainframe's hello and the two commands, nothing lost or rejected.
  EXPECT_EQ(t.uplink.accepted, 3u);
  EXPECT_EQ(t.uplink.reject + t.uplink.bad_crc + t.uplink.framing + t.uplink.seq_gap, 0u);

  mainframe_.send(link::Stop{});
  const RunResult result = last_cycle();
  EXPECT_EQ(result, RunResult::stopped);
  EXPECT_EQ(exit_status(result), 0);
  EXPECT_EQ(fake_.journal, safe_outputs);  // GOHOME again
  EXPECT_THAT(log_.str(), HasSubstr("stopped by the mainframe"));
}

TEST_F(OnboardRunner, ClampFlagsAndTheHoldCauseReachTheMainframe) {
  hello();
  EXPECT_EQ(cycle().hold, link::HoldCause::no_command);

  // Z asked 2 m and pitch 0.5 rad, beyond the simple vehicle's 0.5 m and the default 20 degrees:
  // the Z motor runs to the limit, (0.5 - 0) m / 3 s * 100 counts per m/s = 16.7 -> 17 counts
  // (test_onboard_executive's clamp case at 0.6 m gives the same), and both clamps are flagged.
  Command beyond;
  beyond.y = -0.2;
  beyond.z = 2.0;
  beyond.pitch = 0.5;
  mainframe_.send(beyond);
  auto t = cycle();
  EXPECT_EQ(t.hold, link::HoldCause::none);
  EXPECT_EQ(t.limited, link::z_clamped | link::pitch_clamped);
  EXPECT_EQ(fake_.dacs.written[0], 17);

  // Inside the travel: no flag.
  mainframe_.send(Command{0.0, 0.0, -0.2, 0.3, 0.0, 0.0, CommandMode::position});
  t = cycle();
  EXPECT_EQ(t.limited, 0u);
  EXPECT_EQ(t.hold, link::HoldCause::none);

  // Silence for K = 3 cycles: the third is the watchdog's hold, and the mainframe sees why.
  EXPECT_EQ(cycle().hold, link::HoldCause::none);
  EXPECT_EQ(cycle().hold, link::HoldCause::none);
  t = cycle();
  EXPECT_EQ(t.hold, link::HoldCause::link_watchdog);
  EXPECT_EQ(t.flag, link::ExecutiveFlag::ok) << "a hold for the link is not a device's FLAG";
  EXPECT_EQ(t.limited, 0u) << "no command was fixed in a held cycle";
  EXPECT_EQ(fake_.journal, safe_outputs);

  mainframe_.send(beyond);
  t = cycle();
  EXPECT_EQ(t.hold, link::HoldCause::none);
  EXPECT_EQ(t.limited, link::z_clamped | link::pitch_clamped);
  mainframe_.send(link::Stop{});
  EXPECT_EQ(last_cycle(), RunResult::stopped);
}

TEST(DownlinkTelemetry, MapsEveryHoldAndLimitOfTheExecutive) {
  Telemetry executive;
  executive.limited = z_limited | pitch_limited;
  executive.hold = Hold::not_ready;
  executive.flag = Flag::not_ready;
  auto t = downlink_telemetry(executive, 70000, link::LinkCounters{});
  EXPECT_EQ(t.limited, link::z_clamped | link::pitch_clamped);
  EXPECT_EQ(t.hold, link::HoldCause::not_ready);
  EXPECT_EQ(t.flag, link::ExecutiveFlag::not_ready);
  EXPECT_EQ(t.overruns, 65535u);
  const std::array<std::pair<Hold, link::HoldCause>, 6> holds = {{
      {Hold::none, link::HoldCause::none},
      {Hold::no_command, link::HoldCause::no_command},
      {Hold::link_watchdog, link::HoldCause::link_watchdog},
      {Hold::non_finite, link::HoldCause::non_finite},
      {Hold::not_ready, link::HoldCause::not_ready},
      {Hold::hardware_failure, link::HoldCause::hardware_failure},
  }};
  for (const auto& [hold, cause] : holds) {
    executive.hold = hold;
    EXPECT_EQ(downlink_telemetry(executive, 0, {}).hold, cause);
  }
  executive.limited = pitch_limited;
  EXPECT_EQ(downlink_telemetry(executive, 0, {}).limited, link::pitch_clamped);
}

TEST_F(OnboardRunner, TheDeviceSetBeginsEveryMajorCycleBeforeTheExecutive) {
  cycle_start_ = &journalled_start_;
  hello();
  cycle();
  EXPECT_EQ(fake_.journal, (Journal{"begin_cycle", "all_off", "dacs"}));
  mainframe_.send(position_x(0.15));
  cycle();
  EXPECT_EQ(fake_.journal, (Journal{"begin_cycle", "load", "dacs"}));
  mainframe_.send(link::Stop{});
  EXPECT_EQ(last_cycle(), RunResult::stopped);
  EXPECT_EQ(fake_.journal, safe_outputs);  // no cycle after the stop
}

// The commands the executive takes, for the log: one per cycle that brought one, before the
// cycle's outputs.
TEST_F(OnboardRunner, EachCommandTakenIsRecordedBeforeItsCycle) {
  struct Recorder final : CommandRecorder {
    explicit Recorder(Journal& journal) : journal(journal) {}
    void record(const Command& c) override {
      journal.push_back("command");
      commands.push_back(c);
    }
    Journal& journal;
    std::vector<Command> commands;
  } recorder(fake_.journal);
  recorder_ = &recorder;
  hello();
  cycle();
  EXPECT_TRUE(recorder.commands.empty());
  const Command ace{0.0, 0.5, 0.0, 0.0, 0.0, 0.0, CommandMode::ace};
  mainframe_.send(ace);
  cycle();
  EXPECT_EQ(fake_.journal, (Journal{"command", "all_off", "dacs", "load"}));
  cycle();  // silence: nothing taken, nothing recorded
  ASSERT_EQ(recorder.commands.size(), 1u);
  EXPECT_EQ(recorder.commands[0], ace);
  mainframe_.send(link::Stop{});
  EXPECT_EQ(last_cycle(), RunResult::stopped);
}

TEST_F(OnboardRunner, AbortLeavesEveryActuatorSafeAndExitsNonZero) {
  hello();
  mainframe_.send(position_x(0.15));
  cycle();
  EXPECT_NE(fake_.counters.remaining, JetBuffer{});
  mainframe_.send(link::Abort{});
  const RunResult result = last_cycle();
  EXPECT_EQ(result, RunResult::aborted);
  EXPECT_NE(exit_status(result), 0);
  EXPECT_EQ(fake_.journal, safe_outputs);
  EXPECT_EQ(fake_.counters.remaining, JetBuffer{});
}

TEST_F(OnboardRunner, HardwareFailureSendsTheFailureWordsAndExitsNonZero) {
  hello();
  mainframe_.send(position_x(0.15));
  cycle();
  fake_.navigation.status = DeviceStatus::failure;
  tick();
  const auto t = mainframe_.next_telemetry();
  ASSERT_TRUE(t);
  EXPECT_EQ(t->flag, link::ExecutiveFlag::hardware_failure);
  EXPECT_DOUBLE_EQ(t->x, -99.0 / 1000.0);  // WAIT's -99 in every word, at UL = 1000
  EXPECT_EQ(t->hold, link::HoldCause::hardware_failure);
  ASSERT_EQ(result_.wait_for(patience), std::future_status::ready);
  const RunResult result = result_.get();
  EXPECT_EQ(result, RunResult::hardware_failure);
  EXPECT_NE(exit_status(result), 0);
  EXPECT_EQ(fake_.counters.remaining, JetBuffer{});
  EXPECT_EQ(fake_.dacs.written, DacCounts{});
}

TEST_F(OnboardRunner, TerminationGoesHomeAndExitsZero) {
  hello();
  mainframe_.send(position_x(0.15));
  cycle();
  terminate_ = true;
  const RunResult result = last_cycle();
  EXPECT_EQ(result, RunResult::terminated);
  EXPECT_EQ(exit_status(result), 0);
  EXPECT_EQ(fake_.journal, safe_outputs);
}

// Lowers this process's file size limit to what a file has now, as a full disk would stop it:
// the next write to it fails with EFBIG (SIGXFSZ ignored meanwhile). Restored on destruction.
class FullDisk {
 public:
  explicit FullDisk(const std::filesystem::path& file) {
    ::getrlimit(RLIMIT_FSIZE, &saved_);
    previous_ = std::signal(SIGXFSZ, SIG_IGN);
    const rlimit full{static_cast<rlim_t>(std::filesystem::file_size(file)), saved_.rlim_max};
    ::setrlimit(RLIMIT_FSIZE, &full);
  }
  ~FullDisk() {
    ::setrlimit(RLIMIT_FSIZE, &saved_);
    std::signal(SIGXFSZ, previous_);
  }
  FullDisk(const FullDisk&) = delete;
  FullDisk& operator=(const FullDisk&) = delete;

 private:
  rlimit saved_{};
  void (*previous_)(int) = SIG_DFL;
};

// The device log's disk fills mid-run, thrusters firing: its flush at the next cycle's start
// throws, and the exception leaves run_onboard (flatfloor-onboard: exit_runtime_failure) only
// after GOHOME reached the actuators, not left to the nodes' SYNC watchdog.
TEST_F(OnboardRunner, AnExceptionMidRunMakesEveryActuatorSafeFirst) {
  const auto dir = std::filesystem::temp_directory_path() / "flatfloor-onboard-full-disk";
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  {
    log::Writer writer((dir / "onboard.fflog").string(), "flatfloor-onboard");
    DeviceLog device_log(writer, fake_.devices, nullptr, clock_, std::chrono::seconds(1));
    driven_ = &device_log.devices();
    cycle_start_ = &device_log;
    hello();
    mainframe_.send(position_x(0.15));
    cycle();
    ASSERT_NE(fake_.counters.remaining, JetBuffer{});
    fake_.dacs.written = DacCounts{100, -100, 7};  // so that only GOHOME's zeros can clear them
    {
      const FullDisk full(dir / "onboard.fflog");
      tick();
      ASSERT_EQ(result_.wait_for(patience), std::future_status::ready) << "still running";
      EXPECT_THROW(result_.get(), std::runtime_error);
    }
    EXPECT_EQ(fake_.journal, safe_outputs);
    EXPECT_EQ(fake_.counters.remaining, JetBuffer{});
    EXPECT_EQ(fake_.dacs.written, DacCounts{});
    EXPECT_THAT(log_.str(), HasSubstr("a runtime failure; every thruster off, DACs at zero"));
  }
  std::filesystem::remove_all(dir);
  // Its own exit status: 2 is a bad command line, 0 and 3-5 the results of run_onboard.
  for (const auto result : {RunResult::stopped, RunResult::terminated, RunResult::aborted,
                            RunResult::hardware_failure, RunResult::refused})
    EXPECT_NE(exit_runtime_failure, exit_status(result));
  EXPECT_NE(exit_runtime_failure, 2);
}

link::LinkConfig other_ul() {
  auto c = simple_link();
  c.format.scale.ul = 500;
  return c;
}

class OnboardRunnerOtherMainframe : public OnboardRunner {
 protected:
  OnboardRunnerOtherMainframe() : OnboardRunner(other_ul()) {}
};

TEST_F(OnboardRunnerOtherMainframe, AHelloThatDisagreesIsRefusedNamingTheValueAndTheSide) {
  start();
  // TOM-B's hello reaches a mainframe that refuses it; the mainframe's own hello reaches TOM-B.
  EXPECT_FALSE(mainframe_.wait_for_hello());
  ASSERT_TRUE(clock_.wait_until_idle(patience));
  mainframe_.send_hello();
  const RunResult result = last_cycle();
  EXPECT_EQ(result, RunResult::refused);
  EXPECT_NE(exit_status(result), 0);
  EXPECT_THAT(log_.str(), HasSubstr("UL (words per metre) differs: TOM-B (this end) has 1000, "
                                    "mainframe (peer) has 500"));
  EXPECT_EQ(fake_.counters.loads, 0);
}

// The CAN transport against an ISO-TP peer on an in-process bus: hello and telemetry are
// multi-frame PDUs, which need the peer's flow control; one thread pumps both ends.
TEST(CanTransport, CarriesMultiFramePdusBothWays) {
  can::LoopbackBus bus;
  const link::LinkConfig config = simple_link();
  CanTransport tom_b(bus.open(), config.isotp(link::Role::tom_b));
  link::IsoTpChannel mainframe(bus.open(), config.isotp(link::Role::mainframe));
  link::Session tom_b_session(onboard_hello(config));
  link::Session mainframe_session(config.hello(link::Role::mainframe));

  struct Inbox final : FrameSink {
    std::vector<std::vector<std::uint8_t>> frames;
    void on_frame(std::span<const std::uint8_t> bytes) override {
      frames.emplace_back(bytes.begin(), bytes.end());
    }
  } inbox;
  std::vector<link::Message> to_mainframe;
  const auto pump = [&] {
    for (int k = 0; k < 8; ++k) {
      mainframe.poll(std::chrono::steady_clock::now(), [&](std::span<const std::uint8_t> pdu) {
        if (auto m = mainframe_session.accept(pdu)) to_mainframe.push_back(*m);
      });
      tom_b.poll(inbox);
    }
  };
  const auto mainframe_send = [&](const link::Frame& frame) {
    std::array<std::uint8_t, link::max_frame_bytes> bytes{};
    const std::size_t n = link::encode_frame(frame, bytes);
    ASSERT_TRUE(mainframe.send(std::span<const std::uint8_t>(bytes.data(), n),
                               std::chrono::steady_clock::now()));
    pump();
  };

  ASSERT_TRUE(tom_b.send(tom_b_session.hello()));
  pump();
  EXPECT_EQ(mainframe_session.state(), link::Session::State::running);

  const Command command{0.1, 0.2, -0.3, 0.0, 0.0, 0.0, CommandMode::position};
  mainframe_send(mainframe_session.hello());
  link::Frame command_frame;
  ASSERT_FALSE(mainframe_session.prepare(command, command_frame));
  mainframe_send(command_frame);
  ASSERT_EQ(inbox.frames.size(), 2u);
  EXPECT_FALSE(tom_b_session.accept(inbox.frames[0]));  // the hello, checked and taken
  EXPECT_EQ(tom_b_session.state(), link::Session::State::running);
  const auto received = tom_b_session.accept(inbox.frames[1]);
  ASSERT_TRUE(received);
  EXPECT_EQ(std::get<Command>(*received), command);

  link::Telemetry telemetry;
  telemetry.x = 1.5;
  telemetry.major_cycle = 9;
  link::Frame frame;
  ASSERT_FALSE(tom_b_session.prepare(telemetry, frame));
  ASSERT_TRUE(tom_b.send(frame));
  pump();
  ASSERT_EQ(to_mainframe.size(), 1u);
  EXPECT_EQ(std::get<link::Telemetry>(to_mainframe[0]), telemetry);
}

TEST(OnboardConfigs, TheVehicleAndTheLinkMustAgreeOnTheMajorCycleAndTheScales) {
  VehicleConfig vehicle = simple_vehicle();
  link::LinkConfig link = simple_link();
  EXPECT_EQ(config_mismatch(vehicle, "vehicle.toml", link, "link.toml"), std::nullopt);
  link.major_cycle_ms = 100;
  EXPECT_EQ(config_mismatch(vehicle, "vehicle.toml", link, "link.toml"),
            "major cycle (ms) differs: vehicle.toml has 1000, link.toml has 100");
  link = simple_link();
  vehicle.ua = 2000.0;
  EXPECT_EQ(config_mismatch(vehicle, "vehicle.toml", link, "link.toml"),
            "UA (words per radian) differs: vehicle.toml has 2000, link.toml has 10000");
}

TEST(DownlinkTelemetry, CarriesPostnFlagCycleAndSaturatedOverruns) {
  Telemetry t;
  t.position = {0.5, 1.0, 2.0, 0.1, 0.2, 0.3};
  t.flag = Flag::not_ready;
  t.major_cycle = 42;
  link::LinkCounters uplink;
  uplink.accepted = 7;
  const auto down = downlink_telemetry(t, 70000, uplink);
  EXPECT_EQ((std::array{down.yaw, down.x, down.y, down.z, down.pitch, down.roll}), t.position);
  EXPECT_EQ(down.flag, link::ExecutiveFlag::not_ready);
  EXPECT_EQ(down.major_cycle, 42u);
  EXPECT_EQ(down.overruns, 65535u);
  EXPECT_EQ(down.uplink.accepted, 7u);
}

TEST(LockstepClock, SleepsUntilTheSimulationReachesTheDeadline) {
  LockstepClock clock;
  auto sleeper = std::async(std::launch::async, [&] { clock.sleep_until(10ns); });
  ASSERT_TRUE(clock.wait_until_idle(patience));
  clock.advance_to(5ns);
  ASSERT_TRUE(clock.wait_until_idle(patience));  // 5 < 10: still asleep
  EXPECT_EQ(sleeper.wait_for(0s), std::future_status::timeout);
  clock.advance_to(10ns);
  EXPECT_EQ(sleeper.wait_for(patience), std::future_status::ready);
  clock.advance_to(3ns);  // time never goes back
  EXPECT_EQ(clock.now(), 10ns);
}

TEST(Realtime, NothingAskedIsNothingRefused) { EXPECT_EQ(apply_realtime({}), std::nullopt); }

TEST(Realtime, ImpossibleSettingsAreRefusedWithTheReason) {
  RealtimeOptions cpu;
  cpu.cpu = 100000;
  EXPECT_THAT(apply_realtime(cpu).value_or(""), HasSubstr("CPU affinity: CPU 100000 does not exist"));
  RealtimeOptions priority;
  priority.fifo_priority = 0;
  EXPECT_THAT(apply_realtime(priority).value_or(""),
              HasSubstr("SCHED_FIFO priority 0 is outside 1..99"));
}

}  // namespace
}  // namespace flatfloor::onboard
