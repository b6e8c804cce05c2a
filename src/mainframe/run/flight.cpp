#include "flatfloor/mainframe/link_run.hpp"

#include <cmath>

#include <fmt/format.h>

#include "flatfloor/link/frame.hpp"
#include "flatfloor/link/messages.hpp"

namespace flatfloor::mainframe {
namespace {

const char* to_string(CommandMode mode) {
  switch (mode) {
    case CommandMode::position: return "position";
    case CommandMode::rate: return "rate";
    case CommandMode::ace: return "an ACE firing";
  }
  return "?";
}

// The codec's verdict on a command, before any sequence number is spent on it.
std::optional<link::FieldError> encodable(const Command& command, const link::LinkConfig& link) {
  link::Frame frame;
  return link::encode_message(command, link.format, frame);
}

double seconds(std::chrono::nanoseconds t) { return std::chrono::duration<double>(t).count(); }

}  // namespace

Flight Flight::hand(const MainframeConfig& config, const std::string& config_source,
                    std::span<const HandWord> words, const std::string& hand_source,
                    const link::LinkConfig& link, const std::string& link_source) {
  // SVX's rule (listing lines 164, 212-218): 0 is rate control, anything else position.
  const CommandMode mode = config.model.mode == 0 ? CommandMode::rate : CommandMode::position;
  if (mode != link.mode) {
    throw ConfigError(fmt::format(
        "{}: mdlprm.mode {} makes SVX send {} commands, but the link's command_mode is {} ({}): "
        "both must agree",
        config_source, config.model.mode, to_string(mode), to_string(link.mode), link_source));
  }
  // OMM advances CYCLE per word; the link runs one word per major cycle, so they must be equal
  // or the OMV would fly faster or slower than the floor. 1e-6 ms: a typed decimal is not exactly
  // a whole number of milliseconds as a double.
  if (std::abs(config.model.major_cycle * 1000.0 - link.major_cycle_ms) > 1e-6) {
    throw ConfigError(fmt::format(
        "{}: mdlprm.major_cycle is {} s but the link's major cycle is {} s ({}): OMM must advance "
        "one link period per hand word",
        config_source, config.model.major_cycle, link.major_cycle_ms / 1000.0, link_source));
  }
  Flight flight;
  flight.rows_ = simulate(config, words);
  for (std::size_t k = 0; k < flight.rows_.size(); ++k) {
    if (const auto error = encodable(flight.rows_[k].command, link)) {
      const std::string where = k == 0 ? fmt::format("{}: the initial state (INITCON)", config_source)
                                       : fmt::format("{}:{}", hand_source, k);
      throw InputError(fmt::format("{}: the command at t = {} s cannot be sent: {}", where,
                                   flight.rows_[k].t, error->message));
    }
  }
  return flight;
}

Flight Flight::sequence(CommandSequence commands, const link::LinkConfig& link,
                        const std::string& link_source) {
  for (const auto& entry : commands.entries) {
    // An ACE firing (docs/onboard.md) is open loop: it may come in a run of either mode.
    if (entry.command.mode != link.mode && entry.command.mode != CommandMode::ace) {
      throw InputError(fmt::format(
          "{}:{}: mode {} ({}) but the link's command_mode is {} ({}): every command must be in "
          "the link's mode",
          commands.source, entry.line, static_cast<int>(entry.command.mode),
          to_string(entry.command.mode), to_string(link.mode), link_source));
    }
    if (const auto error = encodable(entry.command, link)) {
      throw InputError(fmt::format("{}:{}: the command at t = {} s cannot be sent: {}",
                                   commands.source, entry.line, seconds(entry.t), error->message));
    }
  }
  Flight flight;
  flight.sequence_ = std::move(commands);
  return flight;
}

std::optional<FlightStep> Flight::next(std::chrono::nanoseconds t) {
  if (sequence_) return FlightStep{sequence_->in_force(t).command, nullptr};
  if (next_row_ == rows_.size()) return std::nullopt;
  const SimulationRow& row = rows_[next_row_++];
  return FlightStep{row.command, &row.state};
}

}  // namespace flatfloor::mainframe
