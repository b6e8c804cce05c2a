// THRSTR and the routines below it, with expectations worked out by hand (comments show how).
#include "flatfloor/onboard/thrusters.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "simple_vehicle.hpp"

namespace flatfloor::onboard {
namespace {

using testing::simple_vehicle;

constexpr double tight = 1e-12;

// ---- G: a = 2, T = 1 throughout ----

TEST(FiringTime, WithinOneMajorCycle) {
  // Fire 0.5 s: 0.5 * 2 * 0.25 = 0.25 m, then coast at 1 m/s for 0.5 s: 0.75 m.
  EXPECT_NEAR(firing_time(0.0, 0.75, 2.0, 1.0), 0.5, tight);
  EXPECT_NEAR(firing_time(0.0, -0.75, 2.0, 1.0), -0.5, tight);
}

TEST(FiringTime, LongerThanOneMajorCycle) {
  // 4 m from rest at 2 m/s^2: t^2 = 4, 2 s (ch. 4.1's "otherwise" case).
  EXPECT_NEAR(firing_time(0.0, 4.0, 2.0, 1.0), 2.0, tight);
  EXPECT_NEAR(firing_time(0.0, -4.0, 2.0, 1.0), -2.0, tight);
  // Moving away at 1 m/s from a target 1 m ahead: t^2 - t - 1 = 0, the golden ratio.
  EXPECT_NEAR(firing_time(-1.0, 1.0, 2.0, 1.0), (1.0 + std::sqrt(5.0)) / 2.0, tight);
}

TEST(FiringTime, BothFormulasMeetAtOneFullCycle) {
  // Firing all cycle from rest covers a T^2 / 2 = 1 m.
  EXPECT_NEAR(firing_time(0.0, 1.0, 2.0, 1.0), 1.0, tight);
  EXPECT_NEAR(firing_time(0.0, 1.0 + 1e-9, 2.0, 1.0), 1.0, 1e-8);
}

TEST(FiringTime, CoastingOntoTheTargetNeedsNoFiring) {
  EXPECT_NEAR(firing_time(1.0, 1.0, 2.0, 1.0), 0.0, tight);
  EXPECT_NEAR(firing_time(0.0, 0.0, 2.0, 1.0), 0.0, tight);
}

TEST(FiringTime, OvershootBrakesWithinTheCycle) {
  // At 2 m/s, 1.25 m to go: brake 0.5 s (2 * 0.5 - 0.25 = 0.75 m, now 1 m/s), coast 0.5 m.
  EXPECT_NEAR(firing_time(2.0, 1.25, 2.0, 1.0), -0.5, tight);
  EXPECT_NEAR(firing_time(-2.0, -1.25, 2.0, 1.0), 0.5, tight);
}

TEST(FiringTime, OvershootBeyondOneCycleBrakesUntilBackAtTheTarget) {
  // At 2 m/s on the target: braking at 2 m/s^2 brings the base back after 2 s (2t - t^2 = 0).
  EXPECT_NEAR(firing_time(2.0, 0.0, 2.0, 1.0), -2.0, tight);
}

TEST(FiringTime, FiringAllCycleOntoTheTargetIsOneCycleNotNaN) {
  // D = X2 = V T + a T^2 / 2 exactly: the radicand T^2 - 2 (D - X1) / a comes out one ulp
  // negative; the listing's RA < 0 guard (line 8117) sends it to the long formula (line 8125).
  // (sqrt(0.35^2 + 2 * 0.4 * 0.55) - 0.35) / 0.4 = (0.75 - 0.35) / 0.4 = 1 s.
  EXPECT_NEAR(firing_time(0.35, 0.55, 0.4, 1.0), 1.0, tight);
  EXPECT_NEAR(firing_time(-0.35, -0.55, 0.4, 1.0), -1.0, tight);
  // TOM-B's own acceleration (2 NTHR THRUST / MASS) at its 0.1 s cycle.
  EXPECT_NEAR(firing_time(0.016, 0.0019534256733494005, 0.070685134669880037, 0.1), 0.1, 1e-9);
}

TEST(FiringTime, BrakingExactlyOntoTheTargetIsNotNaN) {
  // V^2 = 2 a D (0.0441 = 2 * 0.7 * 0.0315): braking from 0.21 m/s at 0.7 m/s^2 stops on the
  // target after V / a = 0.3 s. Line 8108's radicand comes out one ulp negative; it cannot be
  // negative in exact arithmetic on this branch (V T > D + a T^2 / 2 gives V^2 > 2 a D).
  EXPECT_NEAR(firing_time(0.21, 0.0315, 0.7, 0.3), -0.3, 1e-9);
  EXPECT_NEAR(firing_time(-0.21, -0.0315, 0.7, 0.3), 0.3, 1e-9);
}

// ---- The profile law (control_law = profile): a = 2, T = 1, so tau = max(5 s, 10 T) = 10 s ----

TEST(ProfileVelocityChange, FarAwayTheSpeedIsTheBrakingCurveAtHalfTheAuthority) {
  // 1000 m to go: sqrt(2 * 1 * 1000) = 44.7 m/s < 1000 / 10; from 44 m/s, ask 0.72 m/s more.
  EXPECT_NEAR(profile_velocity_change(44.0, 1000.0, 2.0, 1.0), std::sqrt(2000.0) - 44.0, tight);
  EXPECT_NEAR(profile_velocity_change(-44.0, -1000.0, 2.0, 1.0), 44.0 - std::sqrt(2000.0), tight);
}

TEST(ProfileVelocityChange, NearTheTargetTheApproachIsExponential) {
  // 2 m to go: sqrt(4) = 2 m/s > 2 / 10 = 0.2 m/s; from rest, 0.2 m/s.
  EXPECT_NEAR(profile_velocity_change(0.0, 2.0, 2.0, 1.0), 0.2, tight);
  EXPECT_NEAR(profile_velocity_change(0.0, -2.0, 2.0, 1.0), -0.2, tight);
  // At 0.1 s cycles the time constant is the 5 s floor: 0.05 m to go, 0.01 m/s.
  EXPECT_NEAR(profile_velocity_change(0.0, 0.05, 2.0, 0.1), 0.01, tight);
}

TEST(ProfileVelocityChange, OnTheTargetAtRestNothingIsAsked) {
  EXPECT_EQ(profile_velocity_change(0.0, 0.0, 2.0, 1.0), 0.0);
  // On the target but moving: stop.
  EXPECT_NEAR(profile_velocity_change(0.5, 0.0, 2.0, 1.0), -0.5, tight);
}

TEST(ProfileVelocityChange, NeverMoreThanOneCycleOfThrust) {
  // 1000 m away at rest wants 44.7 m/s; one cycle gives a T = 2 m/s.
  EXPECT_DOUBLE_EQ(profile_velocity_change(0.0, 1000.0, 2.0, 1.0), 2.0);
  // Rushing past at 10 m/s: full braking, no more.
  EXPECT_DOUBLE_EQ(profile_velocity_change(10.0, -1.0, 2.0, 1.0), -2.0);
}

// ---- CHECK ----

TEST(CheckThrustLimit, AntiparallelImpulsesAreClippedEach) {
  const auto p = check_thrust_limit({5.0, -4.0}, 3.0);
  EXPECT_DOUBLE_EQ(p.f1, 3.0);
  EXPECT_DOUBLE_EQ(p.f2, -3.0);
  const auto inside = check_thrust_limit({2.0, -1.0}, 3.0);
  EXPECT_DOUBLE_EQ(inside.f1, 2.0);
  EXPECT_DOUBLE_EQ(inside.f2, -1.0);
}

TEST(CheckThrustLimit, ZeroCountsAsPositiveSoZeroAndNegativeAreAntiparallel) {
  const auto p = check_thrust_limit({0.0, -4.0}, 3.0);
  EXPECT_DOUBLE_EQ(p.f1, 0.0);
  EXPECT_DOUBLE_EQ(p.f2, -3.0);
}

TEST(CheckThrustLimit, ParallelImpulsesKeepTheirDifference) {
  // Difference 3 (the torque) kept; the larger clipped to 4, the smaller 4 - 3.
  const auto p = check_thrust_limit({2.0, 5.0}, 4.0);
  EXPECT_DOUBLE_EQ(p.f1, 1.0);
  EXPECT_DOUBLE_EQ(p.f2, 4.0);
  const auto negative = check_thrust_limit({-2.0, -5.0}, 4.0);
  EXPECT_DOUBLE_EQ(negative.f1, -1.0);
  EXPECT_DOUBLE_EQ(negative.f2, -4.0);
  // Difference 4 above the limit 3: the larger at 3, the smaller at max(3 - 3, 0).
  const auto wide = check_thrust_limit({5.0, 1.0}, 3.0);
  EXPECT_DOUBLE_EQ(wide.f1, 3.0);
  EXPECT_DOUBLE_EQ(wide.f2, 0.0);
  const auto inside = check_thrust_limit({1.0, 2.0}, 4.0);
  EXPECT_DOUBLE_EQ(inside.f1, 1.0);
  EXPECT_DOUBLE_EQ(inside.f2, 2.0);
}

TEST(CheckThrustLimit, NegligibleParallelImpulsesBecomeZero) {
  const auto p = check_thrust_limit({5e-5, 5e-5}, 3.0);
  EXPECT_EQ(p.f1, 0.0);
  EXPECT_EQ(p.f2, 0.0);
}

// ---- CTRLW: LX 0.5 m, LY 1 m, limit 2 thrusters * 10 N * 1 s = 20 N s per side ----

double torque_of(const BodyImpulses& b, const VehicleConfig& c) {
  return (b.x.f1 - b.x.f2) * c.lx + (b.y.f1 - b.y.f2) * c.ly;
}

TEST(ControlLaw, Case2TheXPairTakesTheTorque) {
  // |FX| > |FY|: FX1 = 4/2 + 2/(2 * 0.5) = 4, FX2 = 0; nothing left for the Y pair's torque.
  const auto c = simple_vehicle();
  const auto b = control_law(2.0, {4.0, 1.0}, c);
  EXPECT_DOUBLE_EQ(b.x.f1, 4.0);
  EXPECT_DOUBLE_EQ(b.x.f2, 0.0);
  EXPECT_DOUBLE_EQ(b.y.f1, 0.5);
  EXPECT_DOUBLE_EQ(b.y.f2, 0.5);
}

TEST(ControlLaw, Case2PassesWhatCheckClippedToTheYPair) {
  // FX1 = 2 + 30 = 32 -> 20, FX2 = -28 -> -20: the X pair gives 40 * 0.5 = 20 of the 30 N m s;
  // the Y pair the other 10: FY1 = 0.5 + 10/2 = 5.5, FY2 = -4.5.
  const auto c = simple_vehicle();
  const auto b = control_law(30.0, {4.0, 1.0}, c);
  EXPECT_DOUBLE_EQ(b.x.f1, 20.0);
  EXPECT_DOUBLE_EQ(b.x.f2, -20.0);
  EXPECT_DOUBLE_EQ(b.y.f1, 5.5);
  EXPECT_DOUBLE_EQ(b.y.f2, -4.5);
  EXPECT_DOUBLE_EQ(torque_of(b, c), 30.0);
}

TEST(ControlLaw, Case1TheYPairTakesTheTorque) {
  // |FX| <= |FY|: FY1 = 4/2 + 2/2 = 3, FY2 = 1; FX1 = FX2 = 0.5.
  const auto c = simple_vehicle();
  const auto b = control_law(2.0, {1.0, 4.0}, c);
  EXPECT_DOUBLE_EQ(b.y.f1, 3.0);
  EXPECT_DOUBLE_EQ(b.y.f2, 1.0);
  EXPECT_DOUBLE_EQ(b.x.f1, 0.5);
  EXPECT_DOUBLE_EQ(b.x.f2, 0.5);
}

TEST(ControlLaw, Case1PassesWhatCheckClippedToTheXPair) {
  // FY1 = 2 + 25 = 27 -> 20, FY2 = -23 -> -20: 40 of the 50 N m s; the X pair gives 10:
  // FX1 = 0.5 + 10 / (2 * 0.5) = 10.5, FX2 = -9.5.
  const auto c = simple_vehicle();
  const auto b = control_law(50.0, {1.0, 4.0}, c);
  EXPECT_DOUBLE_EQ(b.y.f1, 20.0);
  EXPECT_DOUBLE_EQ(b.y.f2, -20.0);
  EXPECT_DOUBLE_EQ(b.x.f1, 10.5);
  EXPECT_DOUBLE_EQ(b.x.f2, -9.5);
  EXPECT_DOUBLE_EQ(torque_of(b, c), 50.0);
}

TEST(ControlLaw, CasesCompareMagnitudesNotSignedImpulses) {
  // FX = -4, FY = 1: |FX| > |FY| is case 2 (the listing's signed FX <= FY would pick case 1).
  const auto c = simple_vehicle();
  const auto b = control_law(2.0, {-4.0, 1.0}, c);
  EXPECT_DOUBLE_EQ(b.x.f1, 0.0);
  EXPECT_DOUBLE_EQ(b.x.f2, -4.0);
  EXPECT_DOUBLE_EQ(b.y.f1, 0.5);
  EXPECT_DOUBLE_EQ(b.y.f2, 0.5);
}

TEST(ControlLaw, APairFiringBothInReverseStillGivesTheAskedTorque) {
  // FX1 = -2 + 1 = -1, FX2 = -3: torque (-1 + 3) * 0.5 = +1. The listing's SWAP would make it
  // (-3, -1), torque -1 (docs/onboard.md).
  const auto c = simple_vehicle();
  const auto b = control_law(1.0, {-4.0, 0.0}, c);
  EXPECT_DOUBLE_EQ(b.x.f1, -1.0);
  EXPECT_DOUBLE_EQ(b.x.f2, -3.0);
  EXPECT_DOUBLE_EQ(torque_of(b, c), 1.0);
}

// ---- SYMM, NMTHR ----

TEST(Symmetrise, CloseMagnitudesTakeTheSmallerEachWithItsSign) {
  const auto t = symmetrise({0.30, -0.3004}, 0.001);
  EXPECT_DOUBLE_EQ(t[0], 0.30);
  EXPECT_DOUBLE_EQ(t[1], -0.30);
}

TEST(Symmetrise, DistantMagnitudesAreLeftAlone) {
  const auto t = symmetrise({0.3, 0.31}, 0.001);
  EXPECT_DOUBLE_EQ(t[0], 0.3);
  EXPECT_DOUBLE_EQ(t[1], 0.31);
}

TEST(ThrustersToUse, AtLeastOneAtMostAllAndEachWithinOneCycle) {
  EXPECT_EQ(thrusters_to_use(0.0, 1.0, 3), 1);
  EXPECT_EQ(thrusters_to_use(0.4, 1.0, 3), 1);
  EXPECT_EQ(thrusters_to_use(1.0, 1.0, 3), 1);
  EXPECT_EQ(thrusters_to_use(1.2, 1.0, 3), 2);
  EXPECT_EQ(thrusters_to_use(2.5, 1.0, 3), 3);
  EXPECT_EQ(thrusters_to_use(-2.5, 1.0, 3), 3);
  EXPECT_EQ(thrusters_to_use(10.0, 1.0, 3), 3);
  EXPECT_EQ(thrusters_to_use(0.25, 0.1, 5), 3);
  // A whole number of cycles computed an ulp over is that many thrusters, not one more
  // (docs/onboard.md, deviation 10).
  EXPECT_EQ(thrusters_to_use(0.30000000000000004, 0.1, 4), 3);
  EXPECT_EQ(thrusters_to_use(1.3345000000000002 / 13.345, 0.1, 4), 1);
}

// ---- ITABLE, TABLE, FIRE/LDBUF: 10 N thrusters, T = 1 s, 100 counts per cycle ----

std::array<int, 8> counts_of(const FiringTable& t) {
  std::array<int, 8> out{};
  for (std::size_t k = 0; k < 8; ++k) out[k] = t.entries[k].count;
  return out;
}

TEST(FiringTable, ImpulsesBecomeCountsOnTheRightEntries) {
  // F1 = 15 N s: 1.5 s of one thruster, shared by 2: 0.75 s = 75 counts each, entries 0 and 1.
  // F2 = -5 N s: reverse, entry 2 * 2 + 2 = 6, 0.5 s = 50 counts.
  const auto c = simple_vehicle();
  auto table = empty_firing_table(c.frtblx, c.nthrx);
  EXPECT_EQ(table.size, 8);
  fill_firing_table(table, {15.0, -5.0}, c.nthrx, c.sclx, c);
  EXPECT_EQ(counts_of(table), (std::array<int, 8>{75, 75, 0, 0, 0, 0, 50, 0}));
}

TEST(FiringTable, NearlyEqualSidesAreSymmetrised) {
  // 1.0004 s and 0.9998 s differ by less than 0.001 * T: both 0.9998 s, one thruster each, 100
  // counts on entries 0 and 2. Without SYMM side 1 would take 2 thrusters of 50 counts.
  const auto c = simple_vehicle();
  auto table = empty_firing_table(c.frtblx, c.nthrx);
  fill_firing_table(table, {10.004, 9.998}, c.nthrx, c.sclx, c);
  EXPECT_EQ(counts_of(table), (std::array<int, 8>{100, 0, 100, 0, 0, 0, 0, 0}));
}

TEST(FiringTable, JetBufferPutsEachEntryOnItsChannel) {
  auto c = simple_vehicle();
  c.frtblx = {40, 39, 38, 37, 36, 35, 34, 33};
  auto x_table = empty_firing_table(c.frtblx, c.nthrx);
  auto y_table = empty_firing_table(c.frtbly, c.nthry);
  fill_firing_table(x_table, {15.0, -5.0}, c.nthrx, c.sclx, c);
  fill_firing_table(y_table, {0.0, 2.0}, c.nthry, c.scly, c);
  const auto jets = jet_buffer(x_table, y_table);
  JetBuffer expected{};
  expected[39] = 75;  // channel 40
  expected[38] = 75;
  expected[33] = 50;  // entry 6 -> channel 34
  expected[10] = 20;  // Y side 2 forward, entry 2 -> channel 11: 0.2 s
  EXPECT_EQ(jets, expected);
}

// ---- THRSTR ----

// The X pair's and the Y pair's impulses, N s.
void expect_impulses(const BodyImpulses& b, double x1, double x2, double y1, double y2) {
  EXPECT_NEAR(b.x.f1, x1, 1e-9);
  EXPECT_NEAR(b.x.f2, x2, 1e-9);
  EXPECT_NEAR(b.y.f1, y1, 1e-9);
  EXPECT_NEAR(b.y.f2, y2, 1e-9);
}

TEST(ThrusterImpulses, FiringAllCycleOntoTheTargetGivesAFullCycleNotNaN) {
  // At 0.35 m/s with 0.55 m to go G is 1 s (FiringTime above): 1 * 100 * 0.4 = 40 N s, 20 a side.
  const auto c = simple_vehicle();
  VehicleState s;
  s.velocity[x] = 0.35;
  CommandValues cmd;
  cmd.value[x] = 0.55;
  expect_impulses(thruster_impulses(s, cmd, c), 20.0, 20.0, 0.0, 0.0);
}

TEST(ThrusterImpulses, PositionModeTranslationAlongFloorX) {
  // a = min(ACC) = 2 * 2 * 10 / 100 = 0.4 m/s^2. 0.15 m from rest: fire 1 - sqrt(1 - 0.75) =
  // 0.5 s, impulse 0.5 * 100 * 0.4 = 20 N s, split evenly over the X pair.
  const auto c = simple_vehicle();
  VehicleState s;
  CommandValues cmd;
  cmd.value[x] = 0.15;
  expect_impulses(thruster_impulses(s, cmd, c), 10.0, 10.0, 0.0, 0.0);
}

TEST(ThrusterImpulses, FloorImpulseIsTurnedIntoTheBodyFrame) {
  // Heading +90 deg: floor +x is body -y (FTB), so the Y pair fires in reverse.
  const auto c = simple_vehicle();
  VehicleState s;
  s.position[yaw] = std::numbers::pi / 2;
  CommandValues cmd;
  cmd.value[yaw] = std::numbers::pi / 2;
  cmd.value[x] = 0.15;
  expect_impulses(thruster_impulses(s, cmd, c), 0.0, 0.0, -10.0, -10.0);
}

TEST(ThrusterImpulses, RateModeHalvesTheRateErrors) {
  // Impulse 100 * 0.2 / 2 = 10 N s along x; torque 50 * 0.4 / 2 = 10 N m s, all on the X pair
  // (case 2): FX1 = 5 + 10 / (2 * 0.5) = 15, FX2 = -5.
  const auto c = simple_vehicle();
  VehicleState s;
  CommandValues cmd;
  cmd.mode = CommandMode::rate;
  cmd.value[x] = 0.2;
  cmd.value[yaw] = 0.4;
  const auto b = thruster_impulses(s, cmd, c);
  EXPECT_DOUBLE_EQ(b.x.f1, 15.0);
  EXPECT_DOUBLE_EQ(b.x.f2, -5.0);
  EXPECT_DOUBLE_EQ(b.y.f1, 0.0);
  EXPECT_DOUBLE_EQ(b.y.f2, 0.0);
}

TEST(ThrusterImpulses, YawTakesTheShortWayRound) {
  // From 3.0 rad to -3.0 rad is +0.283 rad across pi, not -6 rad back.
  const auto c = simple_vehicle();
  VehicleState s;
  s.position[yaw] = 3.0;
  CommandValues cmd;
  cmd.value[yaw] = -3.0;
  const auto b = thruster_impulses(s, cmd, c);
  EXPECT_GT(torque_of(b, c), 0.0);
}

TEST(ThrusterImpulses, YawImpulseIsTheOnePlannedByG) {
  // alpha = 2 * 10 * 0.5 / 50 = 0.2 rad/s^2; 0.075 rad from rest: fire 1 - sqrt(1 - 0.75) = 0.5 s;
  // angular impulse 50 * 0.2 * 0.5 = 5 N m s (the listing's THRUST * LX * TQ would give half).
  const auto c = simple_vehicle();
  VehicleState s;
  CommandValues cmd;
  cmd.value[yaw] = 0.075;
  EXPECT_NEAR(torque_of(thruster_impulses(s, cmd, c), c), 5.0, 1e-9);
}

TEST(ThrusterImpulses, TheProfileLawAimsAtRestNotAtTheTarget) {
  // 0.15 m from rest (the report's case below fires 20 N s): the profile asks 0.15 / 10 =
  // 0.015 m/s, 1.5 N s, split evenly over the X pair.
  auto c = simple_vehicle();
  c.control_law = ControlLaw::profile;
  VehicleState s;
  CommandValues cmd;
  cmd.value[x] = 0.15;
  const auto b = thruster_impulses(s, cmd, c);
  EXPECT_NEAR(b.x.f1, 0.75, 1e-9);
  EXPECT_NEAR(b.x.f2, 0.75, 1e-9);
  // Already at 0.015 m/s toward it: nothing more to do.
  s.velocity[x] = 0.015;
  const auto coast = thruster_impulses(s, cmd, c);
  EXPECT_NEAR(coast.x.f1 + coast.x.f2, 0.0, 1e-9);
}

TEST(ThrusterImpulses, TheProfileLawsYawTakesOneThrusterCoupleAtMost) {
  // 3 rad to go from rest: the profile wants 0.3 rad/s; one cycle of the X couple gives
  // alpha T = 0.2 rad/s, J alpha T = 10 N m s (on the X pair one of a side's two thrusters). No
  // translation, so case 1: the Y pair takes it, FY1 = 10 / (2 * 1) = 5, FY2 = -5.
  auto c = simple_vehicle();
  c.control_law = ControlLaw::profile;
  VehicleState s;
  CommandValues cmd;
  cmd.value[yaw] = 3.0;
  const auto b = thruster_impulses(s, cmd, c);
  EXPECT_NEAR(torque_of(b, c), 10.0, 1e-9);
  EXPECT_NEAR(b.y.f1, 5.0, 1e-9);
  EXPECT_NEAR(b.y.f2, -5.0, 1e-9);
  EXPECT_NEAR(b.x.f1, 0.0, 1e-9);
}

TEST(ThrusterImpulses, RateModeIsTheSameUnderEitherLaw) {
  auto c = simple_vehicle();
  VehicleState s;
  CommandValues cmd;
  cmd.mode = CommandMode::rate;
  cmd.value[x] = 0.2;
  cmd.value[yaw] = 0.4;
  const auto report = thruster_impulses(s, cmd, c);
  c.control_law = ControlLaw::profile;
  const auto profile = thruster_impulses(s, cmd, c);
  EXPECT_EQ(report.x.f1, profile.x.f1);
  EXPECT_EQ(report.x.f2, profile.x.f2);
}

// ACE: the default vehicle's tables, channels 1-12 the X pair and 13-24 the Y pair, each in
// groups of NTHR: side 1 forward, side 2 forward, side 1 reverse, side 2 reverse; SCLX = 1000
// counts per 0.1 s major cycle, so 1 s of firing is 10,000 counts.
Command ace(double yaw, double x, double y) { return Command{yaw, x, y, 0.0, 0.0, 0.0, CommandMode::ace}; }

TEST(AceJetBuffer, ATranslationFiresBothSidesOfItsPairTheSameWay) {
  const VehicleConfig c;
  const auto forward = ace_jet_buffer(ace(0.0, 2.0, 0.0), c);
  ASSERT_TRUE(forward);
  for (int ch = 1; ch <= 40; ++ch)
    EXPECT_EQ((*forward)[ch - 1], ch <= 6 ? 20000 : 0) << "channel " << ch;
  const auto left_reverse = ace_jet_buffer(ace(0.0, 0.0, -0.5), c);
  ASSERT_TRUE(left_reverse);
  for (int ch = 1; ch <= 40; ++ch)
    EXPECT_EQ((*left_reverse)[ch - 1], ch >= 19 && ch <= 24 ? 5000 : 0) << "channel " << ch;
}

TEST(AceJetBuffer, ARotationFiresTheXPairAsACouple) {
  const VehicleConfig c;
  const auto turn = ace_jet_buffer(ace(1.25, 0.0, 0.0), c);
  ASSERT_TRUE(turn);
  // Side 1 forward (1-3) and side 2 reverse (10-12): CTRLW's positive torque (f1 - f2) L.
  for (int ch = 1; ch <= 40; ++ch)
    EXPECT_EQ((*turn)[ch - 1], (ch <= 3 || (ch >= 10 && ch <= 12)) ? 12500 : 0) << "channel " << ch;
  const auto back = ace_jet_buffer(ace(-1.25, 0.0, 0.0), c);
  ASSERT_TRUE(back);
  for (int ch = 1; ch <= 40; ++ch)
    EXPECT_EQ((*back)[ch - 1], (ch >= 4 && ch <= 9) ? 12500 : 0) << "channel " << ch;
}

TEST(AceJetBuffer, RefusesTwoAxesNonFiniteAndLongerThanACounter) {
  const VehicleConfig c;
  EXPECT_FALSE(ace_jet_buffer(ace(0.5, 0.5, 0.0), c));
  EXPECT_FALSE(ace_jet_buffer(ace(0.0, std::nan(""), 0.0), c));
  EXPECT_TRUE(ace_jet_buffer(ace(0.0, 3.2767, 0.0), c));   // 32767 counts
  EXPECT_FALSE(ace_jet_buffer(ace(0.0, 3.2768, 0.0), c));  // 32768
  const auto none = ace_jet_buffer(ace(0.0, 0.0, 0.0), c);  // a coast
  ASSERT_TRUE(none);
  EXPECT_EQ(*none, JetBuffer{});
}

}  // namespace
}  // namespace flatfloor::onboard
