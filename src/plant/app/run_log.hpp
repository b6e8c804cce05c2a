#pragma once
// The plant's streams in the run log (docs/plant.md, "The log"); every call does nothing when no
// log was asked for.

#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "flatfloor/can/frame.hpp"
#include "flatfloor/log/log.hpp"
#include "flatfloor/plant/dynamics.hpp"
#include "flatfloor/plant/process.hpp"
#include "flatfloor/plant/sensors.hpp"

namespace flatfloor::plant {

class RunLog {
 public:
  RunLog(const std::string& path, log::WriterOptions options);  // path empty: no log
  RunLog(const RunLog&) = delete;
  RunLog& operator=(const RunLog&) = delete;
  ~RunLog();

  // plant.state: the true state; `motors` are the continuous Z, pitch, roll positions.
  void state(std::int64_t t_ns, const Dynamics& plant, const std::array<double, motor_count>& motors);
  // plant.counters: channels loaded this cycle, channels on, the count of each channel.
  void counters(std::int64_t t_ns, std::uint64_t loaded, const CounterLoads& counts);
  void dacs(std::int64_t t_ns, const DacLoads& counts);
  void inertial(std::int64_t t_ns, const InertialReading& r, bool firing);
  void navigation(std::int64_t t_ns, const NavigationReading& r);
  // can: the frames of one instant are written once time moves on (or at flush), in CAN-id order.
  // They reach the plant's bus monitor in an order that depends on how the processes happened to
  // be scheduled; id order is the one arbitration gives pending frames on a real bus, and makes a
  // lockstep run's can.csv the same bytes every time.
  void frame(std::int64_t t_ns, const can::Frame& f);
  void event(std::int64_t t_ns, EventCode code, double value);
  void flush();

 private:
  void write_instant();

  std::unique_ptr<log::Writer> writer_;
  std::vector<can::Frame> instant_;  // the frames of instant_ns_ not yet written
  std::int64_t instant_ns_ = 0;
  log::StreamId state_ = 0, counters_ = 0, dacs_ = 0, inertial_ = 0, navigation_ = 0, can_ = 0,
                events_ = 0;
};

}  // namespace flatfloor::plant
