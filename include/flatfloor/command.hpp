#pragma once
// The command string of report ch. 3.1, in engineering units: what SVX produces and what the link
// carries up to TOM-B (the link scales it to 16-bit words with UL and UA).

namespace flatfloor {

// Word 7 of the command string (ch. 3.1): 1 position control, 0 rate control; 2 an ACE firing
// (ch. 4.4, lines 1095-1105: "ACE was commanded to fire an appropriate set of thrusters"), the
// calibration runs' open-loop firings (docs/onboard.md, "ACE firings").
enum class CommandMode : int { rate = 0, position = 1, ace = 2 };

struct Command {
  // Position mode: angles in rad, positions in m (floor frame), Z the pivot height in m.
  // Rate mode: the same quantities per second (rad/s, m/s).
  // ACE mode: yaw, x and y are signed firing times in s of a pure rotation (positive
  // counter-clockwise), a pure translation along body X and along body Y; at most one is non-zero
  // and z, pitch, roll are zero.
  double yaw = 0.0;
  double x = 0.0;
  double y = 0.0;
  double z = 0.0;
  double pitch = 0.0;
  double roll = 0.0;
  CommandMode mode = CommandMode::position;

  bool operator==(const Command&) const = default;
};

}  // namespace flatfloor
