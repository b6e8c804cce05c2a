#pragma once
// CSV files for `flatfloor-mainframe svx`: state vectors in, commands out.
//
// States: the header line `s1,s2,...,s14`, then one state vector per line, S(1)..S(14) in the
// report's order (ch. 3.1). Commands: the header `cmd_yaw,cmd_x,cmd_y,cmd_z,cmd_pitch,cmd_roll,
// cmd_mode`, reals in the shortest form that reads back as the same double, the mode 0 or 1.
// A trailing carriage return on a line is ignored; spaces or tabs around a field are not allowed.

#include <filesystem>
#include <istream>
#include <ostream>
#include <string>
#include <vector>

#include "flatfloor/command.hpp"
#include "flatfloor/mainframe/hand_controller.hpp"  // InputError
#include "flatfloor/mainframe/state_vector.hpp"

namespace flatfloor::mainframe {

// Throws InputError naming the file, the line and column, and what was expected: a wrong header,
// a wrong number of fields, a field that is not a number, or a NaN or infinite value.
std::vector<StateVector> read_state_csv(const std::filesystem::path& file);
// The same from a stream; `source` names it in error messages.
std::vector<StateVector> read_state_csv(std::istream& in, const std::string& source);

// Written as every output file is (flatfloor/log/output.hpp); throws std::runtime_error naming
// the file if it cannot be written.
void write_command_csv(const std::filesystem::path& file, const std::vector<Command>& commands);
void write_command_csv(std::ostream& out, const std::vector<Command>& commands);

}  // namespace flatfloor::mainframe
