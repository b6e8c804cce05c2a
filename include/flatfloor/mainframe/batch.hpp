#pragma once
// The mainframe's batch interface: OMM driven by a hand-controller file, each major cycle's state
// vector through SVX, the rows written as CSV (the contract of `flatfloor-mainframe simulate`).

#include "flatfloor/command.hpp"
#include "flatfloor/mainframe/config.hpp"
#include "flatfloor/mainframe/hand_controller.hpp"
#include "flatfloor/mainframe/state_vector.hpp"

#include <filesystem>
#include <iosfwd>
#include <span>
#include <vector>

namespace flatfloor::mainframe {

struct SimulationRow {
  double t = 0.0;  // s
  StateVector state;
  Command command;
};

// Row 0 is the initial state at t = 0; row k the state after k major cycles, one per hand word
// (OMVMDL's loop: the run ends with the hand file, as HNDCTL's END= does).
std::vector<SimulationRow> simulate(const MainframeConfig& config, std::span<const HandWord> hand);

// Header `t,x,y,z,vx,vy,vz,lx,ly,lz,q1,q2,q3,q4,m,cmd_yaw,...,cmd_mode`, reals in the shortest
// form that reads back as the same double. Written as every output file is
// (flatfloor/log/output.hpp): "-" is stdout, a device or FIFO is written in place, a file is
// replaced only when complete; throws naming the file.
void write_simulation_csv(const std::filesystem::path& file, std::span<const SimulationRow> rows);
void write_simulation_csv(std::ostream& out, std::span<const SimulationRow> rows);

}  // namespace flatfloor::mainframe
