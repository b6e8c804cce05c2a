#pragma once
// Direct TOM-B command sequences (report ch. 4.5: the closed-loop tests commanded TOM-B itself,
// no OMM): a CSV file whose rows are command strings (ch. 3.1), each in force from its time until
// the next row's. The format (docs/omm-svx.md, "The mainframe on the link"):
//
//   # comment lines start with '#', anywhere in the file
//   t,yaw,x,y,z,pitch,roll,mode
//   0,0.5235987755982988,0.05,0,0,0,0,1
//
// t in s on the run's timeline (the first row at exactly 0, so that a command is in force from the
// first cycle; then strictly increasing); yaw, pitch, roll in rad and x, y, z in m (floor frame, z
// the pivot height); mode as word 7: 1 position, 0 rate, when the six values are per second
// (rad/s, m/s). SI throughout: a 30 degree yaw is 0.5235987755982988. Fields are plain numbers
// without spaces; a trailing CR is dropped; a blank line is an error (it is more likely a
// mistake than a wish).

#include <chrono>
#include <cstddef>
#include <filesystem>
#include <istream>
#include <string>
#include <vector>

#include "flatfloor/command.hpp"
#include "flatfloor/mainframe/hand_controller.hpp"  // InputError

namespace flatfloor::mainframe {

struct CommandEntry {
  std::chrono::nanoseconds t{0};  // from the row's t, rounded to the nearest ns
  Command command;
  std::size_t line = 0;  // in the file, for messages
};

struct CommandSequence {
  std::string source;                 // the file, for messages
  std::vector<CommandEntry> entries;  // at least one; the first at 0; t strictly increasing

  // The entry in force at t: the last one not after t (the first one for t < 0).
  const CommandEntry& in_force(std::chrono::nanoseconds t) const;
};

// The latest t a row may have: a run of about 31 years is a typing mistake, not a scenario.
inline constexpr double max_sequence_time = 1e9;  // s

// Throws InputError naming the file and line (and column, with its name) and what was expected:
// a wrong header, a wrong number of fields, a value that is not a finite number, a mode other
// than 0 or 1, a first t other than 0, a t not after the previous row's, no rows at all.
CommandSequence read_command_sequence(const std::filesystem::path& file);
// The same from a stream; `source` names it in messages.
CommandSequence read_command_sequence(std::istream& in, const std::string& source);

}  // namespace flatfloor::mainframe
