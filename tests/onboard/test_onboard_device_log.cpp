// flatfloor-onboard --log: every reading and output of a major cycle lands in the run log, at the
// cycle clock's time, and the executive sees the devices unchanged.
#include <gtest/gtest.h>

#include "fakes.hpp"
#include "flatfloor/log/log.hpp"
#include "flatfloor/onboard/device_log.hpp"
#include "flatfloor/onboard/lockstep_clock.hpp"
#include "temp_dir.hpp"

namespace flatfloor::onboard {
namespace {

using namespace std::chrono_literals;

struct Starts final : CycleStart {
  int calls = 0;
  void begin_cycle() override { ++calls; }
};

class DeviceLogTest : public tests::TempDirTest {
 protected:
  DeviceLogTest() : TempDirTest("onboard") {}
};

TEST_F(DeviceLogTest, EachReadingAndOutputIsLoggedAtTheCycleTime) {
  const std::string path = (dir_ / "onboard.fflog").string();
  testing::FakeVehicle vehicle;
  vehicle.inertial.samples.count = 2;
  vehicle.inertial.samples.channel[0] = {10.0, 11.0};
  vehicle.inertial.samples.channel[1] = {-5.0, -6.0};
  vehicle.inertial.samples.channel[2] = {1.0, 2.0};
  vehicle.navigation.fix = {100.0, -200.0, 3000.0};
  vehicle.resolvers.counts = {1, 2, 3};
  LockstepClock clock;
  clock.advance_to(1s);
  Starts starts;
  {
    log::Writer writer(path, "flatfloor-onboard");
    DeviceLog device_log(writer, vehicle.devices, &starts, clock, 100ms);
    Devices& d = device_log.devices();
    device_log.begin_cycle();
    InertialSamples samples;
    ASSERT_EQ(d.inertial.read(samples), DeviceStatus::ok);
    EXPECT_EQ(samples.channel[0][1], 11.0);  // passed through
    NavigationFix fix;
    ASSERT_EQ(d.navigation.read(fix), DeviceStatus::ok);
    ResolverCounts resolvers;
    ASSERT_EQ(d.resolvers.read(resolvers), DeviceStatus::ok);
    JetBuffer jets{};
    jets[0] = 500;
    jets[39] = 7;
    ASSERT_EQ(d.counters.load(jets), DeviceStatus::ok);
    ASSERT_EQ(d.dacs.set(DacCounts{-1, 0, 2047}), DeviceStatus::ok);
    ASSERT_EQ(d.counters.all_off(), DeviceStatus::ok);
    EXPECT_EQ(vehicle.counters.remaining, JetBuffer{});
    EXPECT_EQ(vehicle.journal, (testing::Journal{"load", "dacs", "all_off"}));
  }
  EXPECT_EQ(starts.calls, 1);

  const auto inertial = log::read_stream(path, "onboard.inertial");
  ASSERT_EQ(inertial.size(), 2u);
  EXPECT_EQ(inertial[0].t_ns, 950'000'000);  // the first of two samples, half a period back
  EXPECT_EQ(inertial[1].t_ns, 1'000'000'000);
  EXPECT_EQ(inertial[1].values, (std::vector<double>{11.0, -6.0, 2.0}));
  const auto nav = log::read_stream(path, "onboard.navigation");
  ASSERT_EQ(nav.size(), 1u);
  EXPECT_EQ(nav[0].values, (std::vector<double>{100.0, -200.0, 3000.0}));
  EXPECT_EQ(log::read_stream(path, "onboard.resolvers").at(0).values, (std::vector<double>{1, 2, 3}));
  const auto counters = log::read_stream(path, "onboard.counters");
  ASSERT_EQ(counters.size(), 2u);
  EXPECT_EQ(counters[0].values.size(), 40u);
  EXPECT_EQ(counters[0].values[0], 500.0);
  EXPECT_EQ(counters[0].values[39], 7.0);
  EXPECT_EQ(counters[1].values, std::vector<double>(40, 0.0));  // the all-off
  EXPECT_EQ(log::read_stream(path, "onboard.dacs").at(0).values, (std::vector<double>{-1, 0, 2047}));
}

TEST_F(DeviceLogTest, EachCommandIsLoggedWithItsModeAtTheCycleTime) {
  const std::string path = (dir_ / "onboard.fflog").string();
  testing::FakeVehicle vehicle;
  LockstepClock clock;
  {
    log::Writer writer(path, "flatfloor-onboard");
    DeviceLog device_log(writer, vehicle.devices, nullptr, clock, 100ms);
    clock.advance_to(2s);
    device_log.record(Command{0.5, 1.0, -2.0, 0.1, 0.2, 0.3, CommandMode::position});
    clock.advance_to(2100ms);
    device_log.record(Command{0.0, -1.25, 0.0, 0.0, 0.0, 0.0, CommandMode::ace});
  }
  const auto commands = log::read_stream(path, "onboard.command");
  ASSERT_EQ(commands.size(), 2u);
  EXPECT_EQ(commands[0].t_ns, 2'000'000'000);
  EXPECT_EQ(commands[0].values, (std::vector<double>{1, 0.5, 1.0, -2.0, 0.1, 0.2, 0.3}));
  EXPECT_EQ(commands[1].t_ns, 2'100'000'000);
  EXPECT_EQ(commands[1].values, (std::vector<double>{2, 0.0, -1.25, 0, 0, 0, 0}));
}

// In real time a cycle wakes late now and then and the nodes' answers take a while: the readings
// belong to the cycle's SYNC, and the samples to the time between two SYNCs, so that the log's
// times increase and the samples cover the time they were taken in.
TEST_F(DeviceLogTest, ReadingsTakeTheCycleStartAndSamplesSpreadBetweenTwoStarts) {
  const std::string path = (dir_ / "onboard.fflog").string();
  testing::FakeVehicle vehicle;
  vehicle.inertial.samples.count = 2;
  LockstepClock clock;
  {
    log::Writer writer(path, "flatfloor-onboard");
    DeviceLog device_log(writer, vehicle.devices, nullptr, clock, 100ms);
    InertialSamples samples;
    NavigationFix fix;
    for (const auto start : {1000ms, 1130ms, 1200ms}) {  // the second cycle woke 30 ms late
      clock.advance_to(start);
      device_log.begin_cycle();
      clock.advance_to(start + 8ms);  // the answers came 8 ms after the SYNC
      ASSERT_EQ(device_log.devices().inertial.read(samples), DeviceStatus::ok);
      ASSERT_EQ(device_log.devices().navigation.read(fix), DeviceStatus::ok);
    }
  }
  std::vector<std::int64_t> times;
  for (const auto& s : log::read_stream(path, "onboard.inertial")) times.push_back(s.t_ns);
  EXPECT_EQ(times, (std::vector<std::int64_t>{950'000'000, 1'000'000'000, 1'065'000'000,
                                              1'130'000'000, 1'165'000'000, 1'200'000'000}));
  const auto nav = log::read_stream(path, "onboard.navigation");
  ASSERT_EQ(nav.size(), 3u);
  EXPECT_EQ(nav[1].t_ns, 1'130'000'000);
}

TEST_F(DeviceLogTest, AFailedReadingIsNotLogged) {
  const std::string path = (dir_ / "onboard.fflog").string();
  testing::FakeVehicle vehicle;
  vehicle.navigation.status = DeviceStatus::not_ready;
  LockstepClock clock;
  {
    log::Writer writer(path, "flatfloor-onboard");
    DeviceLog device_log(writer, vehicle.devices, nullptr, clock, 100ms);
    NavigationFix fix;
    EXPECT_EQ(device_log.devices().navigation.read(fix), DeviceStatus::not_ready);
    device_log.begin_cycle();  // no device set's own start: nothing to call
  }
  EXPECT_TRUE(log::read_stream(path, "onboard.navigation").empty());
}

}  // namespace
}  // namespace flatfloor::onboard
