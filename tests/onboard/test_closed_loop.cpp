// The executive against the plant's rigid-body model, in one process and in lockstep (simulated
// time only): report ch. 4.5's run, +5 cm along x and a 30 degree yaw, then hold (line 1138).
// Errors are the plant's true state against the command.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <string>

#include "flatfloor/onboard/executive.hpp"
#include "flatfloor/onboard/frames.hpp"
#include "flatfloor/plant/dynamics.hpp"
#include "flatfloor/plant/in_process_devices.hpp"

namespace flatfloor::onboard {
namespace {

constexpr double degree = std::numbers::pi / 180.0;
// The acceptance band.
constexpr double position_band = 0.005;   // m
constexpr double yaw_band = 0.5 * degree;  // rad
constexpr int cycles_per_second = 10;
constexpr int hold_cycles = 60 * cycles_per_second;
constexpr int settle_limit_cycles = 120 * cycles_per_second;

// The executive's default vehicle. Its EPSL of 2.5 mm sits inside the 5 mm acceptance band:
// once every axis is in its deadband nothing fires and the base coasts, so it holds only within
// a band wider than EPSL (docs/onboard.md, "Closed loop and the control law").
VehicleConfig vehicle(ControlLaw law) {
  VehicleConfig c;
  c.control_law = law;
  return c;
}

struct Errors {
  double x = 0.0;
  double y = 0.0;
  double yaw = 0.0;
  bool within() const {
    return std::abs(x) <= position_band && std::abs(y) <= position_band &&
           std::abs(yaw) <= yaw_band;
  }
};

class ClosedLoop {
 public:
  ClosedLoop(const VehicleConfig& vehicle, const plant::PlantConfig& body)
      : plant_(body), devices_(plant_, vehicle), executive_(vehicle) {}

  // One major cycle: the executive reads the plant and loads the counters, then the plant runs.
  void cycle(const Command& command) {
    const auto telemetry = executive_.major_cycle(&command, devices_.devices());
    ASSERT_EQ(telemetry.hold, Hold::none);
    channels_fired_ += telemetry.thrusters_fired;
    for (const auto count : plant_.remaining()) counts_loaded_ += count;
    devices_.run_major_cycle();
  }

  Errors errors(const Command& command) const {
    const auto& s = plant_.state();
    return {command.x - s.position.x(), command.y - s.position.y(),
            wrap_angle(command.yaw - s.yaw)};
  }

  const plant::Dynamics& plant() const { return plant_; }
  long channels_fired() const { return channels_fired_; }
  long counts_loaded() const { return counts_loaded_; }

 private:
  plant::Dynamics plant_;
  plant::InProcessDevices devices_;
  Executive executive_;
  long channels_fired_ = 0;
  long counts_loaded_ = 0;
};

struct Run {
  int settle_cycles = -1;  // first cycle from which the base stayed in the band; -1: never
  Errors worst_hold;       // largest errors over the 60 s hold
  Errors worst_steady;     // over its last 30 s: the deadband's slow coast, no approach left
  Errors final;
  long firings = 0;
  double impulse = 0.0;  // N s
  bool held = true;      // settled, then in the band on every cycle of the hold
};

double worse(double a, double b) { return std::abs(b) > std::abs(a) ? b : a; }

// Commands `command` until the base is within the band, then holds for 60 s and asserts the band
// on every cycle of the hold.
// `expect`: false to measure a run that may fail (the table logic with a jet failed).
Run settle_and_hold(const Command& command, const char* name,
                    const VehicleConfig& executive = vehicle(ControlLaw::profile),
                    const plant::PlantConfig& body = plant::tom_b(), bool expect = true) {
  ClosedLoop loop(executive, body);
  Run run;
  for (int k = 0; k < settle_limit_cycles && run.settle_cycles < 0; ++k) {
    loop.cycle(command);
    if (loop.errors(command).within()) run.settle_cycles = k + 1;
  }
  run.held = run.settle_cycles >= 0;
  EXPECT_TRUE(run.held || !expect) << name << ": not within the band after 120 s";
  for (int k = 0; k < hold_cycles && run.held; ++k) {
    loop.cycle(command);
    const auto e = loop.errors(command);
    run.held = e.within();
    EXPECT_TRUE(e.within() || !expect) << name << ": out of the band " << k + 1 << " cycles into the hold: x "
                            << e.x << " m, y " << e.y << " m, yaw " << e.yaw / degree << " deg";
    run.worst_hold = {worse(run.worst_hold.x, e.x), worse(run.worst_hold.y, e.y),
                      worse(run.worst_hold.yaw, e.yaw)};
    if (k >= hold_cycles / 2)
      run.worst_steady = {worse(run.worst_steady.x, e.x), worse(run.worst_steady.y, e.y),
                          worse(run.worst_steady.yaw, e.yaw)};
  }
  run.final = loop.errors(command);
  run.firings = loop.channels_fired();
  run.impulse = loop.plant().total_impulse();
  // Every firing ends within its major cycle (CHECK, NMTHR), so the plant's impulse is each
  // loaded count's tick of thrust, and every channel the telemetry counted reached the plant.
  const auto& plant = loop.plant().config();
  // (Not where a jet of the plant is missing: its loads fire nothing.)
  if (plant.thrust_drop_factor == 1.0 && plant.thrusters.size() == plant::tom_b().thrusters.size()) {
    EXPECT_NEAR(run.impulse, loop.counts_loaded() * plant.counter_tick * plant.thrust, 1e-6);
  }
  EXPECT_EQ(run.firings, loop.plant().firings());
  std::printf("%s: settled in %.1f s; worst in the 60 s hold x %.2f mm, y %.2f mm, yaw %.3f deg "
              "(last 30 s: %.2f mm, %.2f mm, %.3f deg); final x %.2f mm, y %.2f mm, yaw %.3f "
              "deg; %ld firings, %.1f N s\n",
              name, run.settle_cycles / double(cycles_per_second), run.worst_hold.x * 1e3,
              run.worst_hold.y * 1e3, run.worst_hold.yaw / degree, run.worst_steady.x * 1e3,
              run.worst_steady.y * 1e3, run.worst_steady.yaw / degree, run.final.x * 1e3,
              run.final.y * 1e3, run.final.yaw / degree, run.firings, run.impulse);
  return run;
}

Command position(double x, double yaw) {
  Command c;
  c.x = x;
  c.yaw = yaw;
  return c;
}

TEST(ClosedLoop, Chapter45RunSettlesAndHolds) {
  const auto run = settle_and_hold(position(0.05, 30.0 * degree), "ch. 4.5 run");
  EXPECT_LE(run.settle_cycles, 60 * cycles_per_second);
  EXPECT_GT(run.firings, 0);
  EXPECT_LT(run.firings, 2000);
  // A rest-to-rest 5 cm in t s needs a peak speed of at least 0.05 / t, given and taken back.
  EXPECT_GT(run.impulse, 2.0 * 1132.77 * 0.05 / (run.settle_cycles / double(cycles_per_second)));
  EXPECT_LT(run.impulse, 500.0);
}

VehicleConfig optimal(ControlLaw law = ControlLaw::profile) {
  auto c = vehicle(law);
  c.allocation = ThrusterAllocation::optimal;
  return c;
}

// The plant with the jet of `channel` stuck off.
plant::PlantConfig without_jet(int channel) {
  auto body = plant::tom_b();
  std::erase_if(body.thrusters, [&](const plant::Thruster& t) { return t.channel == channel; });
  return body;
}

// The ch. 4.5 run with the optimal allocator: the same pass bands and settling time on about
// half the firings. On this frictionless plant the impulse is what the moves need (124.5 N s
// against the tables' 120.1: docs/onboard.md, "The optimal allocator").
TEST(ClosedLoop, TheOptimalAllocatorSettlesAsFastOnFewerFirings) {
  const auto table = settle_and_hold(position(0.05, 30.0 * degree), "ch. 4.5 run, tables");
  const auto lp = settle_and_hold(position(0.05, 30.0 * degree), "ch. 4.5 run, optimal",
                                  optimal());
  EXPECT_TRUE(lp.held);
  EXPECT_LE(lp.settle_cycles, table.settle_cycles * 11 / 10);
  EXPECT_LT(lp.firings, table.firings * 7 / 10);
  EXPECT_LT(lp.impulse, table.impulse * 1.1);
}

// Any one of the 24 jets stuck off from the start, the executive told so (failed_jets): the
// optimal allocator still settles and holds; the table logic, which fires the jet anyway,
// fails for at least one.
TEST(ClosedLoop, WithAnyOneJetFailedTheOptimalAllocatorStillHolds) {
  int table_failures = 0;
  for (int channel = 1; channel <= 24; ++channel) {
    auto c = optimal();
    c.failed_jets = std::uint64_t{1} << (channel - 1);
    const auto name = "jet " + std::to_string(channel) + " failed";
    const auto lp = settle_and_hold(position(0.05, 30.0 * degree), (name + ", optimal").c_str(), c,
                                    without_jet(channel));
    EXPECT_TRUE(lp.held) << name;
    const auto table = settle_and_hold(position(0.05, 30.0 * degree), (name + ", tables").c_str(),
                                       vehicle(ControlLaw::profile), without_jet(channel), false);
    table_failures += table.held ? 0 : 1;
  }
  std::printf("the table logic failed the hold with %d of the 24 jets failed\n", table_failures);
  EXPECT_GT(table_failures, 0);
}

TEST(ClosedLoop, PureTranslationSettlesAndHolds) {
  const auto run = settle_and_hold(position(0.05, 0.0), "translation");
  EXPECT_LE(run.settle_cycles, 60 * cycles_per_second);
  EXPECT_GT(run.impulse, 2.0 * 1132.77 * 0.05 / (run.settle_cycles / double(cycles_per_second)));
  EXPECT_LT(run.impulse, 200.0);
}

TEST(ClosedLoop, PureYawSettlesAndHolds) {
  const auto run = settle_and_hold(position(0.0, 30.0 * degree), "yaw");
  EXPECT_LE(run.settle_cycles, 60 * cycles_per_second);
  EXPECT_LT(run.impulse, 500.0);
}

TEST(ClosedLoop, RatesFromTheGyroAndAccelerometersSettleToo) {
  // Ch. 4.5's other method (line 1136), with ideal sensors.
  auto executive = vehicle(ControlLaw::profile);
  executive.rate_source = RateSource::inertial;
  const auto run = settle_and_hold(position(0.05, 30.0 * degree), "inertial rates", executive);
  EXPECT_LE(run.settle_cycles, 60 * cycles_per_second);
}

TEST(ClosedLoop, TheVehicleOfChapter44StillSettles) {
  // Thrust down to 70 % after 0.5 s of firing, the c.g. 2 cm off the axis, kinetic friction of
  // 0.005 m/s^2 (mu = 5e-4) and a floor sloping 1e-5 along x: none of them in the executive's data.
  auto body = plant::tom_b();
  body.thrust_drop_factor = 0.7;
  body.cg_offset = {0.0, 0.02};
  body.translational_friction = 0.005;
  body.floor_tilt = {1e-4, 0.0};
  const auto run = settle_and_hold(position(0.05, 30.0 * degree), "ch. 4.4 effects",
                                   vehicle(ControlLaw::profile), body);
  EXPECT_LE(run.settle_cycles, 60 * cycles_per_second);
  const auto lp = settle_and_hold(position(0.05, 30.0 * degree), "ch. 4.4 effects, optimal",
                                  optimal(), body);
  EXPECT_LE(lp.settle_cycles, 60 * cycles_per_second);
}

TEST(ClosedLoop, TableOneOnesVehicleWithItsOwnDataSettles) {
  // 1360.5 kg, 100 kg m^2, 13.2 N in both the plant and the executive's config.
  auto executive = vehicle(ControlLaw::profile);
  executive.mass = 1360.5;
  executive.jzz = 100.0;
  executive.thrust = 13.2;
  const auto run =
      settle_and_hold(position(0.05, 30.0 * degree), "Table 1-1", executive, plant::table_1_1());
  EXPECT_LE(run.settle_cycles, 60 * cycles_per_second);
}

// The report's law (ch. 4.1's G with CHECK's cap), recorded: it does not settle.
TEST(ClosedLoop, TheReportsLawSwingsAboutTheTarget) {
  ClosedLoop loop(vehicle(ControlLaw::report), plant::tom_b());
  const auto command = position(0.05, 30.0 * degree);
  double low = 1e9;
  double high = -1e9;
  double worst_yaw = 0.0;
  for (int k = 0; k < 120 * cycles_per_second; ++k) {
    loop.cycle(command);
    if (k < 60 * cycles_per_second) continue;
    const auto& s = loop.plant().state();
    low = std::min(low, s.position.x());
    high = std::max(high, s.position.x());
    worst_yaw = worse(worst_yaw, loop.errors(command).yaw);
  }
  std::printf("report's law, 60-120 s: x from %.2f to %.2f cm, worst yaw %.3f deg, %ld firings, "
              "%.1f N s\n",
              low * 100, high * 100, worst_yaw / degree, loop.channels_fired(),
              loop.plant().total_impulse());
  // Measured: x from 3.43 to 6.63 cm, about 9000 firings and 11,500 N s in 120 s.
  EXPECT_GT(high - low, 0.02);
  EXPECT_LT(high - low, 0.05);
  EXPECT_LT(low, 0.05 - position_band);
  EXPECT_GT(high, 0.05 + position_band);
  EXPECT_LT(std::abs(worst_yaw), yaw_band);  // yaw does settle (line 1134's pointing)
}

// ACE firings on the plant (ch. 4.4): each moves the base the way the command says, and a firing
// the mainframe repeats every cycle fires once.
class AceRun {
 public:
  AceRun() : plant_(plant::tom_b()), devices_(plant_, vehicle(ControlLaw::profile)),
             executive_(vehicle(ControlLaw::profile)) {}
  void run(const Command& command, int cycles) {
    for (int k = 0; k < cycles; ++k) {
      const auto telemetry = executive_.major_cycle(&command, devices_.devices());
      ASSERT_EQ(telemetry.hold, Hold::none);
      loads_ += telemetry.thrusters_fired > 0;
      devices_.run_major_cycle();
    }
  }
  const plant::BodyState& state() const { return plant_.state(); }
  int loads() const { return loads_; }

 private:
  plant::Dynamics plant_;
  plant::InProcessDevices devices_;
  Executive executive_;
  int loads_ = 0;
};

Command ace_firing(double yaw, double x, double y) {
  return Command{yaw, x, y, 0.0, 0.0, 0.0, CommandMode::ace};
}

TEST(AceFirings, ATranslationAlongXMovesTheBaseForwardWithoutTurning) {
  AceRun run;
  run.run(ace_firing(0.0, 1.0, 0.0), 30);  // the same command for 3 s: one firing of 1 s
  EXPECT_EQ(run.loads(), 1);
  // 6 thrusters of the default plant for 1 s: v = 6 F t / m, no friction in tom_b().
  const auto body = plant::tom_b();
  const double v = 6.0 * body.thrust * 1.0 / body.mass;
  EXPECT_NEAR(run.state().velocity.x(), v, 1e-6);
  EXPECT_NEAR(run.state().velocity.y(), 0.0, 1e-9);
  EXPECT_NEAR(run.state().yaw_rate, 0.0, 1e-9);
}

TEST(AceFirings, ARotationTurnsCounterClockwiseAndAFiringAfterACoastFiresAgain) {
  AceRun run;
  run.run(ace_firing(0.5, 0.0, 0.0), 10);
  const double after_one = run.state().yaw_rate;
  EXPECT_GT(after_one, 0.0);
  EXPECT_NEAR(run.state().velocity.norm(), 0.0, 1e-9);
  run.run(ace_firing(0.0, 0.0, 0.0), 5);  // coast
  run.run(ace_firing(0.5, 0.0, 0.0), 10);
  EXPECT_EQ(run.loads(), 2);
  EXPECT_NEAR(run.state().yaw_rate, 2.0 * after_one, 1e-9);
}

TEST(AceFirings, AlongYTheBaseMovesLeft) {
  AceRun run;
  run.run(ace_firing(0.0, 0.0, 0.3), 10);
  EXPECT_GT(run.state().velocity.y(), 0.0);
  EXPECT_NEAR(run.state().velocity.x(), 0.0, 1e-9);
  EXPECT_NEAR(run.state().yaw_rate, 0.0, 1e-9);
}

}  // namespace
}  // namespace flatfloor::onboard
