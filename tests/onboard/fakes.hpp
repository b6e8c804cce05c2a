#pragma once
// In-process fakes of TOM-B's devices: they record what the executive wrote, in order, and hand
// back whatever readings and statuses a test sets.

#include <string>
#include <vector>

#include "flatfloor/onboard/devices.hpp"

namespace flatfloor::onboard::testing {

// Every write of every device, in order, so a test can check that thrusters come before motors.
using Journal = std::vector<std::string>;

class FakeDownCounters : public DownCounters {
 public:
  explicit FakeDownCounters(Journal& journal) : journal_(journal) {}
  DeviceStatus load(const JetBuffer& counts) override {
    journal_.push_back("load");
    for (std::size_t k = 0; k < counts.size(); ++k)
      if (counts[k] != 0) remaining[k] = counts[k];
    ++loads;
    return status;
  }
  DeviceStatus all_off() override {
    journal_.push_back("all_off");
    remaining = {};
    ++offs;
    return status;
  }
  DeviceStatus read_back(JetBuffer& out) override {
    out = remaining;
    return status;
  }

  JetBuffer remaining{};
  int loads = 0;
  int offs = 0;
  DeviceStatus status = DeviceStatus::ok;

 private:
  Journal& journal_;
};

class FakeDacs : public Dacs {
 public:
  explicit FakeDacs(Journal& journal) : journal_(journal) {}
  DeviceStatus set(const DacCounts& counts) override {
    journal_.push_back("dacs");
    written = counts;
    return status;
  }
  DeviceStatus read_back(DacCounts& out) override {
    out = written;
    return status;
  }

  DacCounts written{};
  DeviceStatus status = DeviceStatus::ok;

 private:
  Journal& journal_;
};

class FakeResolvers : public Resolvers {
 public:
  DeviceStatus read(ResolverCounts& out) override {
    out = counts;
    return status;
  }
  ResolverCounts counts{};
  DeviceStatus status = DeviceStatus::ok;
};

class FakeInertialSampler : public InertialSampler {
 public:
  DeviceStatus read(InertialSamples& out) override {
    out = samples;
    return status;
  }
  InertialSamples samples;
  DeviceStatus status = DeviceStatus::ok;
};

class FakeNavigation : public Navigation {
 public:
  DeviceStatus read(NavigationFix& out) override {
    out = fix;
    return status;
  }
  NavigationFix fix;
  DeviceStatus status = DeviceStatus::ok;
};

// One of each, wired into the Devices the executive takes.
struct FakeVehicle {
  Journal journal;
  FakeDownCounters counters{journal};
  FakeDacs dacs{journal};
  FakeResolvers resolvers;
  FakeInertialSampler inertial;
  FakeNavigation navigation;
  Devices devices{counters, dacs, resolvers, inertial, navigation};
};

}  // namespace flatfloor::onboard::testing
