#include "flatfloor/mainframe/batch.hpp"

#include "csv_output.hpp"
#include "flatfloor/log/output.hpp"
#include "flatfloor/mainframe/omm.hpp"
#include "flatfloor/mainframe/svx.hpp"

#include <fmt/format.h>

#include <stdexcept>

namespace flatfloor::mainframe {

std::vector<SimulationRow> simulate(const MainframeConfig& config,
                                    std::span<const HandWord> hand) {
  Omm omm(config);
  Svx svx(config.svx);
  std::vector<SimulationRow> rows;
  rows.reserve(hand.size() + 1);
  rows.push_back({omm.time(), omm.state(), svx(omm.state(), config.model.mode)});
  for (std::size_t k = 0; k < hand.size(); ++k) {
    try {
      omm.major_cycle(decode(hand[k], config.model));
      rows.push_back({omm.time(), omm.state(), svx(omm.state(), config.model.mode)});
    } catch (const std::exception& e) {
      throw std::runtime_error(
          fmt::format("major cycle {} (hand line {}): {}", k + 1, k + 1, e.what()));
    }
  }
  return rows;
}

void write_simulation_csv(std::ostream& out, std::span<const SimulationRow> rows) {
  CsvWriter csv(out);
  csv.header({"t", "x", "y", "z", "vx", "vy", "vz", "lx", "ly", "lz", "q1", "q2", "q3", "q4", "m",
              "cmd_yaw", "cmd_x", "cmd_y", "cmd_z", "cmd_pitch", "cmd_roll", "cmd_mode"});
  for (const auto& row : rows) {
    csv.real(row.t);
    for (double s : row.state.to_array()) csv.real(s);
    csv.command(row.command);
    csv.end_row();
  }
  csv.flush();
}

void write_simulation_csv(const std::filesystem::path& file, std::span<const SimulationRow> rows) {
  log::write_output(file, [&](std::ostream& out) { write_simulation_csv(out, rows); });
}

}  // namespace flatfloor::mainframe
