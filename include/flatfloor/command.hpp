#pragma once
// The command string of report ch. 3.1, in engineering units: what SVX produces and what the link
// carries up to TOM-B (the link scales it to 16-bit words with UL and UA).

namespace flatfloor {

// Word 7 of the command string (ch. 3.1): 1 position control, 0 rate control.
enum class CommandMode : int { rate = 0, position = 1 };

struct Command {
  // Position mode: angles in rad, positions in m (floor frame), Z the pivot height in m.
  // Rate mode: the same quantities per second (rad/s, m/s).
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
