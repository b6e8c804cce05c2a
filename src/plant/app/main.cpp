// flatfloor-plant: TOM-B on the flat floor behind its CAN device nodes, and in lockstep the
// simulation's clock (docs/plant.md, docs/simulation.md).
#include <CLI/CLI.hpp>

#include <iostream>

#include "flatfloor/cli.hpp"

#include "flatfloor/plant/process.hpp"

int main(int argc, char** argv) {
  CLI::App app{"flatfloor-plant: TOM-B's dynamics, sensors and device nodes on a CAN bus"};
  flatfloor::plant::ProcessOptions options;
  flatfloor::plant::add_options(app, options);
  if (const auto status = flatfloor::parse_command_line(app, argc, argv)) return *status;
  return flatfloor::plant::run_plant(options, std::cerr);
}
