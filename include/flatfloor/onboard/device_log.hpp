#pragma once
// flatfloor-onboard --log: the commands the executive took and what it read from and wrote to its
// devices, every major cycle, in the run log (docs/log.md). A decorator on the device boundary
// and a recorder of the commands: the executive does not know, and the same streams come from
// the vehicle on hardware and from a simulation, so the calibration tool (docs/calibration.md)
// reads either. Streams, each sample at the cycle's time (the readings: at its start, its SYNC):
//   onboard.command     mode, yaw, x, y, z, pitch, roll  each command taken; mode 0 rate,
//                       1 position, 2 ACE; values in rad and m (rate: per s; ACE: firing s)
//   onboard.inertial    gyro, accel_x, accel_y [count]  each sample, spread evenly since the last
//                                                       cycle's start, the last at this one's
//   onboard.navigation  x, y, heading [count]
//   onboard.resolvers   z, pitch, roll [count]
//   onboard.counters    ch1..ch40 [count]               every load; all zero for an all-off
//   onboard.dacs        z, pitch, roll [count]          every set
// The buffer is flushed at the start of each major cycle (CycleStart), so a crash loses at most
// the cycle in progress.

#include <chrono>

#include "flatfloor/log/log.hpp"
#include "flatfloor/onboard/devices.hpp"
#include "flatfloor/onboard/periodic_loop.hpp"
#include "flatfloor/onboard/runner.hpp"

namespace flatfloor::onboard {

class DeviceLog final : public CycleStart, public CommandRecorder {
 public:
  // `next` is the device set's own cycle start (nullptr if none). The writer, devices and clock
  // outlive this.
  DeviceLog(log::Writer& writer, Devices& devices, CycleStart* next, CycleClock& clock,
            std::chrono::nanoseconds period);
  DeviceLog(const DeviceLog&) = delete;
  DeviceLog& operator=(const DeviceLog&) = delete;

  Devices& devices() { return devices_; }
  void begin_cycle() override;
  void record(const Command& command) override;

 private:
  std::int64_t now() { return clock_.now().count(); }
  std::int64_t reading_time();

  class Counters final : public DownCounters {
   public:
    explicit Counters(DeviceLog& log) : log_(log) {}
    DeviceStatus load(const JetBuffer& counts) override;
    DeviceStatus all_off() override;
    DeviceStatus read_back(JetBuffer& remaining) override;

   private:
    DeviceLog& log_;
  };
  class Dacs final : public onboard::Dacs {
   public:
    explicit Dacs(DeviceLog& log) : log_(log) {}
    DeviceStatus set(const DacCounts& counts) override;
    DeviceStatus read_back(DacCounts& counts) override;

   private:
    DeviceLog& log_;
  };
  class Resolvers final : public onboard::Resolvers {
   public:
    explicit Resolvers(DeviceLog& log) : log_(log) {}
    DeviceStatus read(ResolverCounts& counts) override;

   private:
    DeviceLog& log_;
  };
  class Inertial final : public InertialSampler {
   public:
    explicit Inertial(DeviceLog& log) : log_(log) {}
    DeviceStatus read(InertialSamples& samples) override;

   private:
    DeviceLog& log_;
  };
  class Navigation final : public onboard::Navigation {
   public:
    explicit Navigation(DeviceLog& log) : log_(log) {}
    DeviceStatus read(NavigationFix& fix) override;

   private:
    DeviceLog& log_;
  };

  void log_counts(const JetBuffer& counts);

  log::Writer& writer_;
  Devices& inner_;
  CycleStart* next_;
  CycleClock& clock_;
  std::chrono::nanoseconds period_;
  bool cycle_started_ = false;
  std::int64_t cycle_start_ns_ = 0;
  std::int64_t previous_start_ns_ = 0;
  log::StreamId command_id_, inertial_id_, navigation_id_, resolvers_id_, counters_id_, dacs_id_;
  Counters counters_{*this};
  Dacs dacs_{*this};
  Resolvers resolvers_{*this};
  Inertial inertial_{*this};
  Navigation navigation_{*this};
  Devices devices_{counters_, dacs_, resolvers_, inertial_, navigation_};
};

}  // namespace flatfloor::onboard
