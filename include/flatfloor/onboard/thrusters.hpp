#pragma once
// TOM-B's thruster logic (report ch. 4.1-4.2; listing THRSTR, G, CTRLW, CHECK, ITABLE, TABLE,
// SYMM, NMTHR, FIRE, LDBUF). Impulses in N s, times in s, torques as angular impulses in N m s.
// docs/onboard.md lists every place this departs from the listing, with its line.

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <optional>

#include "flatfloor/command.hpp"
#include "flatfloor/onboard/devices.hpp"
#include "flatfloor/onboard/state.hpp"
#include "flatfloor/onboard/vehicle_config.hpp"

namespace flatfloor::onboard {

// G: the signed firing time along one axis that brings the base from its position with
// `velocity` to `displacement` ahead of it at the end of the major cycle, firing from the start
// of the cycle with `acceleration` (> 0) and coasting after (ch. 4.1, lines 973-979). The sign
// is the direction of the thrust; a magnitude above `major_cycle` means the target is out of reach
// within the cycle (or, braking, cannot be stopped at in time).
double firing_time(double velocity, double displacement, double acceleration, double major_cycle);

// The profile law along one axis (control_law = profile): the signed velocity change for this
// major cycle that puts the base on a speed profile toward `displacement` ahead, one that
// arrives at rest: min(sqrt(2 (a / 2) d), d / tau) at d to go, braking at half of `acceleration`
// (> 0) and with tau = max(5 s, 10 major cycles) near the target. At most `acceleration` times
// `major_cycle`: never more than one cycle of the planned thrust can give.
double profile_velocity_change(double velocity, double displacement, double acceleration,
                               double major_cycle);

// Impulses of the two sides of one thruster axis: side 1 at lever arm +L, side 2 at -L, so the
// pair gives a force f1 + f2 and a torque (f1 - f2) * L. A negative impulse fires the reverse
// thrusters.
struct SidePair {
  double f1 = 0.0;
  double f2 = 0.0;
};

// CHECK: limits a pair to what one side can deliver in one major cycle, `limit` = NTHR * THRUST
// * MAJOR (N s). Antiparallel impulses are clipped each; parallel ones keep their difference (the
// torque) where they can and give up translation.
SidePair check_thrust_limit(SidePair pair, double limit);

struct BodyImpulses {
  SidePair x;  // FX1, FX2
  SidePair y;  // FY1, FY2
};

// CTRLW: splits the body-frame impulse and the angular impulse `torque` over the X and Y pairs.
// The pair with the larger impulse along its own axis takes the torque first and the other pair
// whatever CHECK left over (ch. 4.2, lines 1001-1038).
BodyImpulses control_law(double torque, const Eigen::Vector2d& impulse, const VehicleConfig& c);

// SYMM: two times (or forces) along one line whose magnitudes differ by at most `tolerance` get
// the smaller magnitude, each keeping its sign.
std::array<double, 2> symmetrise(std::array<double, 2> t, double tolerance);

// NMTHR: how many of the `available` thrusters of one side share a firing of `firing_time` s so
// that each fires for at most one major cycle; 1 <= n <= available.
int thrusters_to_use(double firing_time, double major_cycle, int available);

// FRTBLX/FRTBLY: JETBUF channel and down-counter count of each entry, 4 * NTHR entries.
struct FiringTable {
  struct Entry {
    int channel = 0;         // 1..40
    std::uint16_t count = 0;  // down-counter counts; 0: not fired
  };
  std::array<Entry, firing_table_capacity> entries{};
  int size = 0;
};

// ITABLE: the table of one axis with every count zero.
FiringTable empty_firing_table(const std::array<int, firing_table_capacity>& channels,
                               int thrusters_per_side);

// TABLE: turns a side pair's impulses into down-counter counts in `table`.
void fill_firing_table(FiringTable& table, SidePair pair, int thrusters_per_side,
                       double counts_per_cycle, const VehicleConfig& c);

// FIRE/LDBUF: the jet buffer of both tables (channels not in a table stay zero).
JetBuffer jet_buffer(const FiringTable& x_table, const FiringTable& y_table);

// THRSTR before CTRLW: what the control law asks of the jets this cycle, body x and y impulse
// (N s) and the yaw angular impulse (N m s). Any NaN in the inputs propagates to the result.
Eigen::Vector3d body_demand(const VehicleState& state, const CommandValues& command,
                            const VehicleConfig& c);

// THRSTR up to CTRLW: the impulses that drive yaw, x and y to the command (position mode, with
// the config's control law) or halve their rate errors (rate mode). Any NaN in the inputs
// propagates to the result.
BodyImpulses thruster_impulses(const VehicleState& state, const CommandValues& command,
                               const VehicleConfig& c);

// THRSTR's TABLE calls: both firing tables from the impulses.
struct FiringTables {
  FiringTable x;
  FiringTable y;
};
FiringTables firing_tables(const BodyImpulses& impulses, const VehicleConfig& c);

// ACE (report ch. 4.4, lines 1095-1111): the jet buffer of one open-loop firing, `firing` an ACE
// command (yaw, x, y signed firing times in s). A translation fires every thruster of both sides
// of its pair the same way; a rotation fires the X pair as a couple (side 1 forward, side 2
// reverse for a positive turn, as CTRLW's torque (f1 - f2) L). nullopt when more than one time is
// non-zero, a time is not finite, or it is longer than a down counter holds (32767 counts).
std::optional<JetBuffer> ace_jet_buffer(const Command& firing, const VehicleConfig& c);

}  // namespace flatfloor::onboard
