#pragma once
// The mainframe's streams in the run log (docs/omm-svx.md, "The mainframe on the link"), or
// nothing when no log was asked for. Times are the caller's: simulation ns in lockstep,
// CLOCK_MONOTONIC ns in real time.

#include <cstdint>
#include <memory>
#include <span>
#include <string>

#include "flatfloor/command.hpp"
#include "flatfloor/link/frame.hpp"
#include "flatfloor/link/messages.hpp"
#include "flatfloor/log/log.hpp"
#include "flatfloor/mainframe/state_vector.hpp"

namespace flatfloor::mainframe {

class RunLog {
 public:
  // `path` empty: every call does nothing. The command stream's units follow the link's mode
  // (rad and m, or rad/s and m/s); the state stream is declared only when OMM flies.
  RunLog(const std::string& path, CommandMode mode, bool omm);

  void command(std::int64_t t_ns, const Command& command);
  void telemetry(std::int64_t t_ns, const link::Telemetry& telemetry);
  void state(std::int64_t t_ns, const StateVector& state);
  void sent(std::int64_t t_ns, const link::Frame& frame);
  // A block as the deframer handed it over: a frame, or garbage the frame checks will drop.
  void received(std::int64_t t_ns, std::span<const std::uint8_t> block);
  void flush();

 private:
  std::unique_ptr<log::Writer> writer_;
  log::StreamId command_ = 0, telemetry_ = 0, state_ = 0, tx_ = 0, rx_ = 0;
};

}  // namespace flatfloor::mainframe
