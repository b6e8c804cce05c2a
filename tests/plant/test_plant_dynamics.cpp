// TOM-B's rigid-body model and the in-process devices, against figures worked out by hand from
// the default vehicle: m = 1132.77 kg, Jzz = 452.95 kg m^2, F = 13.345 N, LX = 32 in, LY = 31 in,
// one counter tick = 0.1 ms.
#include "flatfloor/plant/dynamics.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>

#include "flatfloor/onboard/vehicle_config.hpp"
#include "flatfloor/plant/in_process_devices.hpp"

namespace flatfloor::plant {
namespace {

constexpr double m = 1132.77;
constexpr double jzz = 452.95;
constexpr double f = 13.345;
constexpr double lx = 32 * 0.0254;
constexpr std::int64_t cycle = 1000;  // ticks in a 0.1 s major cycle

CounterLoads loads(std::initializer_list<std::pair<int, std::uint16_t>> channels) {
  CounterLoads out{};
  for (const auto& [channel, count] : channels) out[static_cast<std::size_t>(channel - 1)] = count;
  return out;
}

TEST(Dynamics, BothXSidesForwardTranslateWithoutTurning) {
  // a = 2 F / m = 0.0235617 m/s^2 for 0.1 s, then 0.1 s of coasting:
  // x = a 0.01 / 2 + a 0.1 * 0.1 = 1.5 a 0.01.
  Dynamics plant(tom_b());
  plant.load(loads({{1, 1000}, {4, 1000}}));
  plant.advance_ticks(2 * cycle);
  const double a = 2 * f / m;
  EXPECT_NEAR(plant.state().velocity.x(), a * 0.1, 1e-12);
  EXPECT_NEAR(plant.state().position.x(), 1.5 * a * 0.01, 1e-12);
  EXPECT_EQ(plant.state().yaw_rate, 0.0);
  EXPECT_NEAR(plant.state().velocity.y(), 0.0, 1e-15);
  EXPECT_NEAR(plant.total_impulse(), 2 * f * 0.1, 1e-9);
  EXPECT_EQ(plant.firings(), 2);
}

TEST(Dynamics, SideOneForwardAndSideTwoReverseAreACouple) {
  // Channel 1 (+x at y = -LX) and channel 10 (-x at y = +LX): no force, torque 2 F LX.
  Dynamics plant(tom_b());
  plant.load(loads({{1, 1000}, {10, 1000}}));
  plant.advance_ticks(cycle);
  const double alpha = 2 * f * lx / jzz;  // 0.047894 rad/s^2, INITOM's WZ / s (line 6849)
  EXPECT_NEAR(plant.state().yaw_rate, alpha * 0.1, 1e-12);
  EXPECT_NEAR(plant.state().yaw, alpha * 0.01 / 2, 1e-12);
  EXPECT_NEAR(plant.state().velocity.norm(), 0.0, 1e-15);
}

// The layout docs/onboard.md gives for the executive's firing tables: entries in groups of NTHR,
// side 1 forward, side 2 forward, side 1 reverse, side 2 reverse; side 1 of the X pair at body
// y = -LX, of the Y pair at x = +LY; each pair's torque (F1 - F2) L.
TEST(Dynamics, EveryFiringTableEntryPushesAsTheExecutiveAssumes) {
  const onboard::VehicleConfig executive;
  for (int axis = 0; axis < 2; ++axis) {
    const auto& table = axis == 0 ? executive.frtblx : executive.frtbly;
    const int nthr = axis == 0 ? executive.nthrx : executive.nthry;
    const double arm = axis == 0 ? executive.lx : executive.ly;
    for (int entry = 0; entry < 4 * nthr; ++entry) {
      const int group = entry / nthr;
      const double sign = group >= 2 ? -1.0 : 1.0;         // reverse
      const double side = group % 2 == 0 ? 1.0 : -1.0;     // side 1: +L
      Dynamics plant(tom_b());
      plant.load(loads({{table[static_cast<std::size_t>(entry)], 1}}));
      plant.advance_ticks(1);
      const double dv = f * 1e-4 / m;
      const auto& v = plant.state().velocity;
      SCOPED_TRACE(testing::Message() << "axis " << axis << " entry " << entry);
      EXPECT_NEAR(axis == 0 ? v.x() : v.y(), sign * dv, dv * 1e-6);
      EXPECT_NEAR(axis == 0 ? v.y() : v.x(), 0.0, dv * 1e-6);
      EXPECT_NEAR(plant.state().yaw_rate, sign * side * f * arm * 1e-4 / jzz, dv * 1e-6);
    }
  }
}

TEST(Dynamics, OneCountIsOneTickOfThrust) {
  Dynamics plant(tom_b());
  plant.load(loads({{1, 1}}));
  plant.advance_ticks(1);
  EXPECT_EQ(plant.remaining()[0], 0);
  plant.advance_ticks(10);
  EXPECT_NEAR(plant.total_impulse(), f * 1e-4, 1e-15);
}

TEST(Dynamics, ALoadRestartsItsChannelsAndLeavesTheOthersRunning) {
  Dynamics plant(tom_b());
  plant.load(loads({{1, 1000}}));
  plant.advance_ticks(400);
  plant.load(loads({{4, 500}}));
  EXPECT_EQ(plant.remaining()[0], 600);
  EXPECT_EQ(plant.remaining()[3], 500);
  plant.load(loads({{1, 1000}}));
  EXPECT_EQ(plant.remaining()[0], 1000);
  plant.all_off();
  EXPECT_EQ(plant.remaining(), CounterLoads{});
}

TEST(Dynamics, ThrustDropsAfterHalfASecondOfContinuousFiring) {
  auto config = tom_b();
  config.thrust_drop_factor = 0.5;
  Dynamics plant(config);
  for (int k = 0; k < 10; ++k) {  // 1 s without a break: 0.5 s at F, 0.5 s at F / 2
    plant.load(loads({{1, 1000}}));
    plant.advance_ticks(cycle);
  }
  EXPECT_NEAR(plant.total_impulse(), f * (0.5 + 0.25), 1e-9);
  // A cycle's pause lets the plenum recover: 4 + 4 cycles, all at full thrust.
  Dynamics paused(config);
  for (int k = 0; k < 9; ++k) {
    if (k != 4) paused.load(loads({{1, 1000}}));
    paused.advance_ticks(cycle);
  }
  EXPECT_NEAR(paused.total_impulse(), f * 0.8, 1e-9);
}

TEST(Dynamics, KineticFrictionStopsTheBaseAtVSquaredOverTwoA) {
  auto config = tom_b();
  config.translational_friction = 0.001;
  BodyState start;
  start.velocity = {0.01, 0.0};
  Dynamics plant(config, start);
  plant.advance_ticks(200000);  // 20 s; stopped after 10 s at 1e-4 / 0.002 = 0.05 m
  EXPECT_EQ(plant.state().velocity.x(), 0.0);
  EXPECT_NEAR(plant.state().position.x(), 0.05, 1e-6);
}

TEST(Dynamics, RotationalFrictionStopsTheTurn) {
  auto config = tom_b();
  config.rotational_friction = 0.002;
  BodyState start;
  start.yaw_rate = 0.01;
  Dynamics plant(config, start);
  plant.advance_ticks(100000);  // stopped after 5 s at 1e-4 / 0.004 = 0.025 rad
  EXPECT_EQ(plant.state().yaw_rate, 0.0);
  EXPECT_NEAR(plant.state().yaw, 0.025, 1e-6);
}

TEST(Dynamics, FloorTiltDriftsTheBase) {
  auto config = tom_b();
  config.floor_tilt = {0.0, 0.001};
  Dynamics plant(config);
  plant.advance_ticks(100000);  // 10 s: y = 0.001 * 100 / 2
  EXPECT_NEAR(plant.state().position.y(), 0.05, 1e-9);
  EXPECT_NEAR(plant.state().velocity.y(), 0.01, 1e-12);
}

TEST(Dynamics, ACgOffTheAxisTurnsTheBaseOnATranslationFiring) {
  // c.g. 0.1 m to the left: arms LX + 0.1 and LX - 0.1, torque 0.2 F.
  auto config = tom_b();
  config.cg_offset = {0.0, 0.1};
  Dynamics plant(config);
  plant.load(loads({{1, 1000}, {4, 1000}}));
  plant.advance_ticks(cycle);
  EXPECT_NEAR(plant.state().yaw_rate, 0.2 * f * 0.1 / jzz, 1e-12);
}

TEST(Dynamics, MotorsFollowTheirDacsToTheEndStops) {
  Dynamics plant(tom_b());
  plant.set_dacs({2047, -2047, 2047});  // full scale: 0.05 m/s, 0.1 rad/s
  plant.advance_ticks(10000);
  // First-order lag of 0.05 s: after 1 s, r (1 - 0.05) of travel.
  EXPECT_NEAR(plant.motors().rate[0], 0.05, 1e-9);
  EXPECT_NEAR(plant.motors().position[0], 0.05 * 0.95, 1e-5);
  EXPECT_NEAR(plant.motors().position[1], -0.1 * 0.95, 1e-5);
  plant.advance_ticks(390000);  // 40 s in all
  EXPECT_DOUBLE_EQ(plant.motors().position[0], 20 * 0.0254);
  EXPECT_EQ(plant.motors().rate[0], 0.0);
  EXPECT_DOUBLE_EQ(plant.motors().position[1], -20 * std::numbers::pi / 180);
  // Roll is continuous: 0.1 (40 - 0.05) rad, wrapped.
  EXPECT_NEAR(plant.motors().position[2], 3.995 - 2 * std::numbers::pi, 1e-5);
  plant.set_dacs({-2047, 0, 0});  // off the end stop again
  plant.advance_ticks(1000);
  EXPECT_LT(plant.motors().position[0], 20 * 0.0254);
}

TEST(Dynamics, TableOneOneIsTheSameLayoutWithTheReportsFigures) {
  const auto c = table_1_1();
  EXPECT_EQ(c.mass, 1360.5);
  EXPECT_EQ(c.jzz, 100.0);
  EXPECT_EQ(c.thrust, 13.2);
  EXPECT_EQ(c.thrusters.size(), 24u);
}

TEST(Dynamics, ABadConfigIsRefused) {
  auto nan_mass = tom_b();
  nan_mass.mass = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(Dynamics{nan_mass}, std::invalid_argument);
  auto twice = tom_b();
  twice.thrusters[1].channel = twice.thrusters[0].channel;
  EXPECT_THROW(Dynamics{twice}, std::invalid_argument);
  auto bent = tom_b();
  bent.thrusters[0].direction = {1.0, 1.0};
  EXPECT_THROW(Dynamics{bent}, std::invalid_argument);
}

// ---- propellant ----

constexpr double isp = 65.0;

PlantConfig with_gas(double gas) {
  auto config = tom_b();
  config.propellant = Propellant{gas, isp};
  return config;
}

TEST(Propellant, AFiringUsesThrustOverIspG0PerThruster) {
  // Two thrusters for 0.1 s: 2 * 13.345 * 0.1 / (65 * 9.80665) = 4.18711 g.
  Dynamics plant(with_gas(136.4));
  plant.load(loads({{1, 1000}, {4, 1000}}));
  plant.advance_ticks(2 * cycle);
  const double used = 2 * f * 0.1 / (isp * 9.80665);
  EXPECT_NEAR(plant.propellant_used(), used, 1e-12);
  EXPECT_NEAR(plant.propellant_used(), 4.18711e-3, 1e-8);
  EXPECT_NEAR(plant.propellant_left(), 136.4 - used, 1e-12);
  EXPECT_NEAR(plant.mass(), m - used, 1e-12);
  EXPECT_FALSE(plant.tank_empty_at());
}

TEST(Propellant, TheBaseSpeedsUpAsTheRocketEquationSays) {
  // 10 s of two thrusters: dv = Isp g0 ln(m0 / m1), 1.8e-4 more than 2 F t / m0.
  Dynamics plant(with_gas(136.4));
  for (int k = 0; k < 100; ++k) {
    plant.load(loads({{1, 1000}, {4, 1000}}));
    plant.advance_ticks(cycle);
  }
  const double m1 = m - 2 * f * 10.0 / (isp * 9.80665);
  EXPECT_NEAR(plant.mass(), m1, 1e-9);
  const double dv = isp * 9.80665 * std::log(m / m1);
  EXPECT_NEAR(plant.state().velocity.x(), dv, 1e-9);
  EXPECT_GT(plant.state().velocity.x() - 2 * f * 10.0 / m, 4e-5);
}

TEST(Propellant, AnEmptyTankEndsThrustAndCountsWhatWasLoaded) {
  // 1 g of gas gives Isp g0 1e-3 = 0.637432 N s: 0.023883 s of two thrusters, then nothing.
  Dynamics plant(with_gas(1e-3));
  for (int k = 0; k < 10; ++k) {
    plant.load(loads({{1, 1000}, {4, 1000}}));
    plant.advance_ticks(cycle);
  }
  const double impulse = isp * 9.80665 * 1e-3;
  EXPECT_NEAR(plant.total_impulse(), impulse, 1e-12);
  EXPECT_EQ(plant.propellant_left(), 0.0);
  EXPECT_NEAR(plant.mass(), m - 1e-3, 1e-12);
  const double lasted = impulse / (2 * f);
  ASSERT_TRUE(plant.tank_empty_at());
  EXPECT_NEAR(*plant.tank_empty_at(), lasted, 1e-4);  // the tick it ran out in
  // Two thrusters loaded for 1 s, all but the gas's 0.0239 s of each dry (to a tick).
  EXPECT_NEAR(plant.dry_thruster_time(), 2 * (1.0 - lasted), 2e-4);
  EXPECT_EQ(plant.firings(), 20);
  // A channel loaded after that gives nothing.
  const auto v = plant.state().velocity;
  plant.load(loads({{13, 1000}}));
  plant.advance_ticks(cycle);
  EXPECT_EQ(plant.state().velocity, v);
}

TEST(Propellant, WithoutAModelTheMassStays) {
  Dynamics plant(tom_b());
  plant.load(loads({{1, 1000}}));
  plant.advance_ticks(cycle);
  EXPECT_EQ(plant.mass(), m);
  EXPECT_EQ(plant.propellant_used(), 0.0);
  EXPECT_TRUE(std::isinf(plant.propellant_left()));
}

// ---- the floor ----

TEST(Floor, ReachingTheEdgeIsACollisionThatStopsTheBase) {
  // Half the floor is 13.1064 m along x; the front corners are 0.7874 m ahead of the c.g.: at
  // 0.1 m/s from x = 12 m the front touches at x = 12.319 m after 3.1886 s.
  auto config = tom_b();
  config.floor = Floor{};
  BodyState start;
  start.position = {12.0, 0.0};
  start.velocity = {0.1, 0.0};
  Dynamics plant(config, start);
  plant.advance_ticks(40000);
  ASSERT_TRUE(plant.collision());
  const auto& hit = *plant.collision();
  EXPECT_EQ(hit.edge, Edge::x_max);
  EXPECT_STREQ(to_string(hit.edge), "+x");
  EXPECT_EQ(hit.corner_name, "front left");
  EXPECT_NEAR(hit.time, (13.1064 - 0.7874 - 12.0) / 0.1, 1e-4);
  EXPECT_NEAR(hit.state.position.x(), 13.1064 - 0.7874, 2e-5);
  EXPECT_GE(hit.corner.x(), 13.1064);
  EXPECT_EQ(plant.state().velocity, Eigen::Vector2d::Zero());
  // Nothing moves after it.
  const double t = plant.time();
  plant.advance_ticks(100);
  EXPECT_EQ(plant.time(), t);
}

TEST(Floor, ATurnedBaseTouchesWithItsCorner) {
  // Yawed 45 degrees: the corner at (0.7874, 0.8128) body sits at floor y = 0.7874 sin 45 +
  // 0.8128 cos 45 = 1.13149 m from the c.g.; drifting along -y from y = -5 m.
  auto config = tom_b();
  config.floor = Floor{};
  BodyState start;
  start.position = {0.0, -5.0};
  start.yaw = std::numbers::pi / 4;
  start.velocity = {0.0, -0.5};
  Dynamics plant(config, start);
  plant.advance_ticks(50000);
  ASSERT_TRUE(plant.collision());
  EXPECT_EQ(plant.collision()->edge, Edge::y_min);
  EXPECT_EQ(plant.collision()->corner_name, "rear right");
  const double reach = (0.7874 + 0.8128) * std::sqrt(0.5);
  EXPECT_NEAR(plant.collision()->state.position.y(), -6.7056 + reach, 6e-5);
}

TEST(Floor, StartingOverTheEdgeIsRefused) {
  auto config = tom_b();
  config.floor = Floor{};
  BodyState start;
  start.position = {12.5, 0.0};
  EXPECT_THROW(Dynamics(config, start), std::invalid_argument);
}

TEST(Floor, ATiltAreaDriftsTheBaseOnlyInsideIt) {
  // Tilt 0.002 m/s^2 along +y in x >= 1 m: a base at x = 2 m drifts, one at x = 0 does not.
  auto config = tom_b();
  config.tilt_areas = {TiltArea{{1.0, -5.0}, {10.0, 5.0}, {0.0, 0.002}}};
  BodyState inside;
  inside.position = {2.0, 0.0};
  Dynamics drifting(config, inside);
  drifting.advance_ticks(100000);  // 10 s: y = 0.002 * 100 / 2
  EXPECT_NEAR(drifting.state().position.y(), 0.1, 1e-9);
  Dynamics resting(config);
  resting.advance_ticks(100000);
  EXPECT_EQ(resting.state().position, Eigen::Vector2d::Zero());
  // Friction larger than the tilt holds the base where it is, and its accelerometers feel the
  // slope (the floor pushes back).
  config.translational_friction = 0.005;
  Dynamics held(config, inside);
  const auto span = advance_sensed(held, 100000);
  EXPECT_EQ(held.state().position, inside.position);
  EXPECT_NEAR(span.body_acceleration.y(), -0.002, 1e-12);
}

// ---- what the sensors feel ----

TEST(Sensed, TheAccelerometersFeelTheThrustAndNotTheTilt) {
  auto config = tom_b();
  config.floor_tilt = {0.003, 0.0};
  BodyState start;
  start.yaw = std::numbers::pi / 2;  // body x along floor y
  Dynamics plant(config, start);
  plant.load(loads({{1, 1000}, {4, 1000}}));
  const auto span = advance_sensed(plant, 500);
  EXPECT_TRUE(span.firing);
  EXPECT_DOUBLE_EQ(span.seconds, 0.05);
  EXPECT_NEAR(span.body_acceleration.x(), 2 * f / m, 1e-12);
  EXPECT_NEAR(span.body_acceleration.y(), 0.0, 1e-12);
  EXPECT_NEAR(plant.state().velocity.x(), 0.003 * 0.05, 1e-12);  // the tilt still moved it
  plant.all_off();
  const auto coasting = advance_sensed(plant, 500);
  EXPECT_FALSE(coasting.firing);
  EXPECT_NEAR(coasting.body_acceleration.norm(), 0.0, 1e-12);
}

TEST(Sensed, SpansCutACycleIntoNearEqualParts) {
  std::int64_t sum = 0;
  for (std::int64_t k = 0; k < 6; ++k) {
    const auto n = span_ticks(1000, 6, k);
    EXPECT_TRUE(n == 166 || n == 167);
    sum += n;
  }
  EXPECT_EQ(sum, 1000);
}

TEST(Dynamics, FollowingACounterNodeFiresWhatItHolds) {
  // The node's counts replace every channel, without counting firings.
  Dynamics plant(tom_b());
  plant.load(loads({{1, 1000}}));
  plant.follow(loads({{4, 300}}));
  plant.advance_ticks(cycle);
  EXPECT_NEAR(plant.total_impulse(), f * 0.03, 1e-12);
  EXPECT_EQ(plant.remaining(), CounterLoads{});
  EXPECT_EQ(plant.firings(), 1);
}

// ---- the executive's device interfaces over the plant ----

TEST(InProcessDevices, ReadingsAreTheTruthInTheConfigsRawUnits) {
  onboard::VehicleConfig c;
  c.navcal = {2.0, 2.0, 0.5};
  c.navoff = {0.1, 0.0, 0.0};
  BodyState start;
  start.position = {1.1, -0.4};
  start.yaw = 0.3;
  Dynamics plant(tom_b(), start);
  InProcessDevices devices(plant, c);
  onboard::NavigationFix fix;
  ASSERT_EQ(devices.devices().navigation.read(fix), onboard::DeviceStatus::ok);
  EXPECT_DOUBLE_EQ(fix.x, 0.5);  // (1.1 - 0.1) / 2
  EXPECT_DOUBLE_EQ(fix.y, -0.2);
  EXPECT_DOUBLE_EQ(fix.heading, 0.6);

  plant.set_dacs({2047, 0, 0});
  plant.advance_ticks(10000);
  onboard::ResolverCounts counts{};
  devices.devices().resolvers.read(counts);
  EXPECT_EQ(counts[0], std::lround(plant.motors().position[0] / 1e-5));
}

TEST(InProcessDevices, CountersFireThePlantAndTheSamplersSeeIt) {
  const onboard::VehicleConfig c;
  Dynamics plant(tom_b());
  InProcessDevices devices(plant, c);
  onboard::InertialSamples before;
  devices.devices().inertial.read(before);
  EXPECT_EQ(before.count, 6u);
  EXPECT_EQ(before.channel[1][0], 0.0);

  devices.devices().counters.load(loads({{1, 1000}, {4, 1000}}));
  devices.run_major_cycle();
  onboard::InertialSamples samples;
  devices.devices().inertial.read(samples);
  // Six samples over 1000 ticks; their mean acceleration times the cycle is the change of speed.
  double sum = 0.0;
  for (std::size_t k = 0; k < samples.count; ++k) sum += samples.channel[1][k];
  EXPECT_NEAR(sum / 6.0 * 0.1, 2 * f * 0.1 / m, 1e-4 * 2 * f * 0.1 / m);
  EXPECT_EQ(samples.channel[0][5], 0.0);  // no turn
  onboard::JetBuffer remaining{};
  devices.devices().counters.read_back(remaining);
  EXPECT_EQ(remaining, onboard::JetBuffer{});
}

TEST(InProcessDevices, AMajorCycleThatIsNotWholeTicksIsRefused) {
  onboard::VehicleConfig c;
  c.major_cycle = 0.10005;
  Dynamics plant(tom_b());
  EXPECT_THROW(InProcessDevices(plant, c), std::invalid_argument);
}

}  // namespace
}  // namespace flatfloor::plant
