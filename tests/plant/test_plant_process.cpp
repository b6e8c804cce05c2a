// flatfloor-plant as a process, in lockstep over the userspace UDP bus, with this test as its
// onboard follower: a DeviceNetwork (src/drivers) on its own endpoint that answers the plant's
// ticks and loads known firings, and the plant's log read back afterwards. Each test has its own
// multicast group and port.
#include <fcntl.h>
#include <poll.h>
#include <sys/wait.h>
#include <unistd.h>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <chrono>
#include <cmath>
#include <fstream>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "flatfloor/can/open_bus.hpp"
#include "flatfloor/drivers/device_network.hpp"
#include "flatfloor/log/log.hpp"
#include "flatfloor/plant/dynamics.hpp"
#include "flatfloor/plant/settings.hpp"
#include "flatfloor/sim/lockstep.hpp"
#include "temp_dir.hpp"

namespace flatfloor::plant {
namespace {

using namespace std::chrono_literals;
using ::testing::HasSubstr;
using ::testing::MatchesRegex;

const std::string plant_binary = std::string(FLATFLOOR_BINARY_DIR) + "/bin/flatfloor-plant";
const std::filesystem::path shipped = std::filesystem::path(FLATFLOOR_SOURCE_DIR) / "config/plant.toml";

// A group per test and a port from the pid: ctest runs each test in a process of its own.
std::string bus_for(int test) {
  return "udp:239.255.77." + std::to_string(test) + ":" + std::to_string(20000 + getpid() % 40000);
}

// flatfloor-plant started with one lockstep follower ("onboard") whose pipe ends this test
// holds; its stderr comes back through a pipe.
class PlantProcess {
 public:
  explicit PlantProcess(std::vector<std::string> args, bool follower = true) {
    int tick[2], done[2], err[2];
    EXPECT_EQ(pipe2(tick, O_CLOEXEC), 0);
    EXPECT_EQ(pipe2(done, O_CLOEXEC), 0);
    EXPECT_EQ(pipe2(err, O_CLOEXEC), 0);
    if (follower) {
      args.insert(args.end(), {"--follower", "onboard:" + std::to_string(done[0]) + ":" +
                                                 std::to_string(tick[1]),
                               "--can-input", "onboard.can_tx"});
    }
    std::vector<char*> argv;
    argv.push_back(const_cast<char*>(plant_binary.c_str()));
    for (auto& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    pid_ = fork();
    if (pid_ == 0) {
      // Only async-signal-safe calls between fork and exec.
      fcntl(done[0], F_SETFD, 0);
      fcntl(tick[1], F_SETFD, 0);
      dup2(err[1], 2);
      execv(plant_binary.c_str(), argv.data());
      _exit(127);
    }
    close(done[0]);
    close(tick[1]);
    close(err[1]);
    tick_in_ = tick[0];
    done_out_ = done[1];
    err_in_ = err[0];
  }
  ~PlantProcess() {
    if (pid_ > 0 && !exited_) {
      kill(pid_, SIGKILL);
      waitpid(pid_, nullptr, 0);
    }
    for (int fd : {tick_in_, done_out_, err_in_})
      if (fd >= 0) close(fd);
  }

  sim::Endpoint endpoint() const { return {"onboard", tick_in_, done_out_}; }
  // The test's ends, closed: the follower is gone.
  void drop_follower() {
    close(tick_in_);
    close(done_out_);
    tick_in_ = done_out_ = -1;
  }

  // Reads stderr to its end (the plant exiting closes it; 60 s at most) and reaps the process.
  int wait_exit() {
    const auto give_up = std::chrono::steady_clock::now() + 60s;
    char chunk[512];
    for (;;) {
      pollfd p{err_in_, POLLIN, 0};
      const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
          give_up - std::chrono::steady_clock::now());
      if (left.count() <= 0 || poll(&p, 1, static_cast<int>(left.count())) <= 0) {
        ADD_FAILURE() << "flatfloor-plant did not exit within 60 s";
        return -1;
      }
      const auto n = read(err_in_, chunk, sizeof chunk);
      if (n <= 0) break;
      stderr_.append(chunk, static_cast<std::size_t>(n));
    }
    int status = 0;
    waitpid(pid_, &status, 0);
    exited_ = true;
    return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  }
  const std::string& stderr_text() const { return stderr_; }

 private:
  pid_t pid_ = -1;
  bool exited_ = false;
  int tick_in_ = -1, done_out_ = -1, err_in_ = -1;
  std::string stderr_;
};

// The onboard's side: answers every tick with a SYNC, the nodes' answers collected, and whatever
// `on_cycle` does with the devices; reports the frames it sent.
struct Onboard {
  // As flatfloor-onboard in lockstep (src/onboard/app/device_factory.cpp): the network's clock
  // is the tick's time, so heartbeats are judged in simulated time whatever the machine's load,
  // and the wait for the nodes' answers is bounded on the wall clock instead.
  explicit Onboard(const std::string& bus_spec)
      : bus(can::open_bus(bus_spec)), net(*bus, network_config(), [this] { return now; }) {}

  static drivers::NetworkConfig network_config() {
    drivers::NetworkConfig c;
    c.heartbeat_period = 100ms;  // the major cycle, as the onboard's device factory sets it
    return c;
  }

  // Runs until the plant says end; returns the ticks answered.
  std::uint64_t follow(const sim::Endpoint& endpoint,
                       const std::function<void(std::uint64_t, drivers::DeviceNetwork&)>& on_cycle) {
    sim::Follower follower(endpoint);
    std::uint64_t ticks = 0;
    for (;;) {
      const auto tick = follower.next(60s);
      if (tick.end) return ticks;
      ++ticks;
      now = tick.time;
      net.sync();
      complete.push_back(collect());
      on_cycle(tick.cycle, net);
      follower.done(tick.cycle, {{"can_tx", bus->counters().sent}});
    }
  }

  // Every reading of the cycle, or false once the wall-clock budget passed (a dead node).
  bool collect() {
    const auto give_up = std::chrono::steady_clock::now() + collect_budget;
    for (;;) {
      net.poll();
      if (net.cycle_complete()) return true;
      if (std::chrono::steady_clock::now() >= give_up) return net.collect(0ms);
      bus->wait_readable(10ms);
    }
  }

  // Ample for the nodes' answers on loopback.
  static constexpr auto collect_budget = 1000ms;

  std::unique_ptr<can::Bus> bus;
  std::chrono::nanoseconds now{0};
  drivers::DeviceNetwork net;
  std::vector<bool> complete;
};

onboard::JetBuffer jets(std::initializer_list<std::pair<int, std::uint16_t>> channels) {
  onboard::JetBuffer out{};
  for (const auto& [channel, count] : channels) out[static_cast<std::size_t>(channel - 1)] = count;
  return out;
}

class PlantProcessTest : public tests::TempDirTest {
 protected:
  PlantProcessTest() : TempDirTest("flatfloor-test-plant-process") {}

  std::string log_path() const { return (dir_ / "plant.fflog").string(); }
  std::string summary_path() const { return (dir_ / "plant.json").string(); }
  nlohmann::json summary() const {
    std::ifstream in(summary_path());
    return nlohmann::json::parse(in);
  }

  // The shipped config with the ch. 4.4 effects off: a frictionless, level floor.
  std::string ideal_config() {
    auto text = tests::read_text(shipped);
    for (const auto& [from, to] :
         {std::pair{"translational_friction = 0.005 ", "translational_friction = 0.0 "},
          std::pair{"rotational_friction = 0.0005 ", "rotational_friction = 0.0 "},
          std::pair{"thrust_drop_factor = 0.8 ", "thrust_drop_factor = 1.0 "},
          std::pair{"cg_offset = [0.0, 0.02]", "cg_offset = [0.0, 0.0]"},
          std::pair{"enabled = true ", "enabled = false "}})
      text = tests::replaced(text, from, to);
    return write("ideal.toml", text).string();
  }
};

constexpr int cycle_ticks = 1000;  // 0.1 s of 0.1 ms counter ticks

TEST_F(PlantProcessTest, ALoadedFiringMovesTheTrueStateAsTheDynamicsPredict) {
  const auto bus = bus_for(1);
  PlantProcess plant({"--bus", bus, "--duration", "1.0", "--log", log_path(), "--summary-json",
                      summary_path()});
  Onboard onboard(bus);
  // At tick 3 (t = 0.3 s) both X side-1 and side-2 forward thrusters for a whole cycle.
  const auto ticks = onboard.follow(plant.endpoint(), [](std::uint64_t k, drivers::DeviceNetwork& net) {
    if (k == 3) {
      EXPECT_EQ(net.devices().counters.load(jets({{1, 1000}, {4, 1000}})), onboard::DeviceStatus::ok);
    }
  });
  EXPECT_EQ(plant.wait_exit(), 0) << plant.stderr_text();
  EXPECT_EQ(ticks, 9u);  // t_1 .. t_9; the plant integrates on to 1.0 s
  for (const bool c : onboard.complete) EXPECT_TRUE(c);
  EXPECT_EQ(onboard.net.fault(), drivers::Fault::none);

  // The same firing in process: [0, 0.3) at rest, the load, then on to 1.0 s.
  const auto settings = default_settings();
  Dynamics expected(settings.body, settings.initial);
  expected.advance_ticks(3 * cycle_ticks);
  expected.load(jets({{1, 1000}, {4, 1000}}));
  expected.advance_ticks(7 * cycle_ticks);

  const auto state = log::read_stream(log_path(), "plant.state");
  ASSERT_EQ(state.size(), 11u);  // t = 0 and every cycle's end
  const auto& last = state.back();
  EXPECT_EQ(last.t_ns, 1'000'000'000);
  EXPECT_NEAR(last.values[0], expected.state().position.x(), 1e-12);
  EXPECT_NEAR(last.values[1], expected.state().position.y(), 1e-12);
  EXPECT_NEAR(last.values[2], expected.state().yaw, 1e-12);
  EXPECT_NEAR(last.values[3], expected.state().velocity.x(), 1e-12);
  EXPECT_NEAR(last.values[9], expected.mass(), 1e-12);
  EXPECT_GT(last.values[0], 1e-4);
  EXPECT_NEAR(state[3].values[0], 0.0, 1e-15);  // t = 0.3 s: not yet moved

  // The counters the loads arrived at, at t = 0.3 s.
  const auto counters = log::read_stream(log_path(), "plant.counters");
  const auto at = std::find_if(counters.begin(), counters.end(),
                               [](const log::Sample& s) { return s.t_ns == 300'000'000; });
  ASSERT_NE(at, counters.end());
  EXPECT_EQ(at->values[0], 2.0);     // loaded
  EXPECT_EQ(at->values[1], 2.0);     // on
  EXPECT_EQ(at->values[2], 1000.0);  // ch1
  EXPECT_EQ(at->values[5], 1000.0);  // ch4
  EXPECT_EQ(at->values[3], 0.0);

  // Six samples a cycle; those of [0.3, 0.4) saw the thrusters firing.
  const auto inertial = log::read_stream(log_path(), "plant.inertial");
  EXPECT_EQ(inertial.size(), 60u);
  for (const auto& s : inertial) {
    const bool in_firing = s.t_ns > 300'000'000 && s.t_ns <= 400'000'000;
    EXPECT_EQ(s.values[6], in_firing ? 1.0 : 0.0) << s.t_ns;
  }

  const auto j = summary();
  EXPECT_EQ(j["firings"], 2);
  EXPECT_NEAR(j["impulse"].get<double>(), expected.total_impulse(), 1e-12);
  EXPECT_NEAR(j["propellant_used"].get<double>(), expected.propellant_used(), 1e-15);
  EXPECT_TRUE(j["collision"].is_null());
  EXPECT_TRUE(j["error"].is_null());
  EXPECT_EQ(j["cycles"], 10);
  // Every frame the onboard sent reached the plant's monitor.
  EXPECT_EQ(j["host_frames"].get<std::uint64_t>(), onboard.bus->counters().sent);
}

TEST_F(PlantProcessTest, OnAFrictionlessFloorTheFiringIsTheHandWorkedOne) {
  // a = 2 F / m = 0.02356 m/s^2 for 0.1 s from t = 0.1 s, then coasting to 0.5 s:
  // x = a 0.01 / 2 + a 0.1 * 0.3 = 3.5 a 0.01.
  const auto bus = bus_for(2);
  PlantProcess plant({"--config", ideal_config(), "--bus", bus, "--duration", "0.5", "--log",
                      log_path()});
  Onboard onboard(bus);
  onboard.follow(plant.endpoint(), [](std::uint64_t k, drivers::DeviceNetwork& net) {
    if (k == 1) net.devices().counters.load(jets({{1, 1000}, {4, 1000}}));
  });
  ASSERT_EQ(plant.wait_exit(), 0) << plant.stderr_text();
  const auto state = log::read_stream(log_path(), "plant.state");
  ASSERT_FALSE(state.empty());
  const double a = 2 * 13.345 / 1132.77;
  EXPECT_NEAR(state.back().values[0], 3.5 * a * 0.01, 1e-12);
  EXPECT_NEAR(state.back().values[3], a * 0.1, 1e-12);
  EXPECT_NEAR(state.back().values[2], 0.0, 1e-15);
  EXPECT_EQ(state.back().values[9], 1132.77);  // no propellant model: the mass stays
}

TEST_F(PlantProcessTest, ACollisionWithTheEdgeStopsTheRunAndSaysWhereAndWhen) {
  // From x = 12.2 m, the front 0.7874 m ahead: 0.1190 m to the +x edge at 13.1064 m, under full
  // X thrust every cycle.
  const auto bus = bus_for(3);
  PlantProcess plant({"--bus", bus, "--duration", "60", "--initial", "12.2,0,0", "--summary-json",
                      summary_path()});
  Onboard onboard(bus);
  const auto ticks = onboard.follow(plant.endpoint(), [](std::uint64_t, drivers::DeviceNetwork& net) {
    net.devices().counters.load(jets({{1, 1000}, {2, 1000}, {3, 1000}, {4, 1000}, {5, 1000}, {6, 1000}}));
  });
  EXPECT_EQ(plant.wait_exit(), 6);
  EXPECT_LT(ticks, 600u);
  EXPECT_THAT(plant.stderr_text(),
              MatchesRegex("flatfloor-plant: collision with the floor edge at t = [0-9.]+ s, "
                           "x = 12\\.31[0-9]+ m, y = -?0\\.[0-9]+ m \\(edge \\+x: the front (left|right) "
                           "corner at x = 13\\.106[0-9]+ m, y = -?[0-9.]+ m\\)\n"));
  const auto j = summary();
  ASSERT_FALSE(j["collision"].is_null());
  EXPECT_EQ(j["collision"]["edge"], "+x");
  EXPECT_NEAR(j["collision"]["x"].get<double>(), 13.1064 - 0.7874, 0.01);
  EXPECT_NEAR(j["time"].get<double>(), 0.1 * static_cast<double>(ticks + 1), 1e-9);
  EXPECT_GT(j["collision"]["t"].get<double>(), j["time"].get<double>() - 0.1);
}

TEST_F(PlantProcessTest, ADacThatDiesStopsItsHeartbeat) {
  const auto bus = bus_for(4);
  PlantProcess plant({"--bus", bus, "--duration", "2.0", "--fault", "dac-dies@1.0", "--log",
                      log_path()});
  Onboard onboard(bus);
  std::optional<std::uint64_t> lost_at;
  onboard.follow(plant.endpoint(), [&](std::uint64_t k, drivers::DeviceNetwork& net) {
    if (!lost_at && net.fault() != drivers::Fault::none) lost_at = k;
  });
  ASSERT_EQ(plant.wait_exit(), 0) << plant.stderr_text();
  EXPECT_EQ(onboard.net.fault(), drivers::Fault::heartbeat_lost);
  EXPECT_EQ(onboard.net.fault_node(), 0x11);
  ASSERT_TRUE(lost_at);
  EXPECT_GE(*lost_at, 11u);  // never before the fault
  EXPECT_LE(*lost_at, 13u);  // by the third collect without a heartbeat (docs/can.md)

  // On the bus: the DAC node's heartbeat (0x711) stops at 1.0 s, the counters' (0x710) goes on.
  const auto frames = log::read_stream(log_path(), "can");
  std::int64_t last_dac = 0, last_counter = 0;
  for (const auto& f : frames) {
    if (f.values[0] == 0x711) last_dac = f.t_ns;
    if (f.values[0] == 0x710) last_counter = f.t_ns;
  }
  EXPECT_LE(last_dac, 1'000'000'000);
  EXPECT_EQ(last_counter, 2'000'000'000);
  const auto events = log::read_stream(log_path(), "plant.events");
  ASSERT_EQ(events.size(), 1u);
  EXPECT_EQ(events[0].values[0], 3.0);  // dac_dies
  EXPECT_EQ(events[0].t_ns, 1'000'000'000);
}

TEST_F(PlantProcessTest, AFollowerThatDiesEndsTheRunWithItsName) {
  const auto bus = bus_for(5);
  PlantProcess plant({"--bus", bus, "--duration", "5", "--summary-json", summary_path()});
  plant.drop_follower();
  EXPECT_EQ(plant.wait_exit(), 1);
  EXPECT_THAT(plant.stderr_text(), HasSubstr("follower onboard, tick 1"));
  // The figures up to then, and why it ended.
  const auto j = summary();
  EXPECT_THAT(j["error"].get<std::string>(), HasSubstr("follower onboard, tick 1"));
  EXPECT_EQ(j["cycles"], 1);
}

TEST_F(PlantProcessTest, BadOptionsAreNamed) {
  {
    PlantProcess plant({"--bus", bus_for(6), "--fault", "dac-explodes@1"}, false);
    EXPECT_EQ(plant.wait_exit(), 2);
    EXPECT_THAT(plant.stderr_text(), HasSubstr("--fault dac-explodes@1: expected KIND@T"));
  }
  {
    PlantProcess plant({"--bus", bus_for(6), "--initial", "40,0,0"}, false);
    EXPECT_EQ(plant.wait_exit(), 2);
    EXPECT_THAT(plant.stderr_text(), HasSubstr("--initial"));
  }
  {
    PlantProcess plant({"--bus", bus_for(6), "--period", "0.10005"}, false);
    EXPECT_EQ(plant.wait_exit(), 2);
    EXPECT_THAT(plant.stderr_text(), HasSubstr("whole number of counter ticks"));
  }
  {
    PlantProcess plant({"--bus", "udp:10.0.0.1:5000"}, false);
    EXPECT_EQ(plant.wait_exit(), 2);
    EXPECT_THAT(plant.stderr_text(), HasSubstr("udp:10.0.0.1:5000"));
  }
}

TEST_F(PlantProcessTest, InRealTimeItRunsOnItsOwnClock) {
  // No follower: 0.3 s of simulated time on the monotonic clock, the base at rest.
  PlantProcess plant({"--bus", bus_for(7), "--duration", "0.3", "--log", log_path(),
                      "--summary-json", summary_path()},
                     false);
  ASSERT_EQ(plant.wait_exit(), 0) << plant.stderr_text();
  const auto state = log::read_stream(log_path(), "plant.state");
  ASSERT_EQ(state.size(), 4u);
  EXPECT_EQ(state[3].t_ns - state[0].t_ns, 300'000'000);  // monotonic stamps, a cycle apart
  EXPECT_EQ(summary()["cycles"], 3);
}

}  // namespace
}  // namespace flatfloor::plant
