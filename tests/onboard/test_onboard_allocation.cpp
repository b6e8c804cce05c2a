// The major cycle allocates nothing once the executive is built: this program counts every
// malloc (interposed for the whole test binary: operator new and Eigen's aligned allocations both
// come through it) around a run of cycles.
#include <gtest/gtest.h>

#include "count_malloc.hpp"

#include <cstdlib>
#include <limits>

#include "fakes.hpp"
#include "flatfloor/onboard/executive.hpp"
#include "simple_vehicle.hpp"

using flatfloor::tests::allocations;

namespace flatfloor::onboard {
namespace {

TEST(MajorCycle, AllocatesNothingAfterConstruction) {
#ifndef FLATFLOOR_COUNT_MALLOC
  GTEST_SKIP() << "allocation counting needs glibc without a sanitizer";
#endif
  testing::FakeVehicle vehicle;
  vehicle.journal.reserve(1000);  // the fake's own log: its short names need no heap either
  auto config = testing::simple_vehicle();
  config.rate_source = RateSource::inertial;
  Executive executive(config);
  vehicle.inertial.samples.count = 6;
  Command command;
  command.x = 0.15;
  command.yaw = 0.3;
  command.z = 0.7;
  Command bad = command;
  bad.y = std::numeric_limits<double>::quiet_NaN();

  {
    // The counter sees an allocation that is not operator new's (Eigen's aligned_malloc is one).
    const long at_start = allocations.load();
    void* volatile p = std::malloc(16);  // volatile: not elided with its free
    std::free(p);
    ASSERT_GT(allocations.load(), at_start) << "malloc is not counted";
  }
  const long before = allocations.load();
  for (int k = 0; k < 50; ++k) {
    vehicle.navigation.fix.x = 0.001 * k;
    executive.major_cycle(k % 7 == 3 ? nullptr : (k % 11 == 5 ? &bad : &command),
                          vehicle.devices);
  }
  EXPECT_EQ(allocations.load() - before, 0);
  EXPECT_LE(vehicle.journal.size(), 1000u);
}

// The optimal allocator's cycle too (allocation = "optimal"), a jet marked failed on the way.
TEST(MajorCycle, TheOptimalAllocatorAllocatesNothingEither) {
  testing::FakeVehicle vehicle;
  vehicle.journal.reserve(1000);
  auto config = testing::simple_vehicle();
  config.allocation = ThrusterAllocation::optimal;
  Executive executive(config);
  Command command;
  command.x = 0.15;
  command.yaw = 0.3;
  command.z = 0.7;
  const long before = allocations.load();
  for (int k = 0; k < 50; ++k) {
    vehicle.navigation.fix.x = 0.001 * k;
    if (k == 20) executive.mark_jet_failed(1);
    executive.major_cycle(&command, vehicle.devices);
  }
  EXPECT_EQ(allocations.load() - before, 0);
}

}  // namespace
}  // namespace flatfloor::onboard
