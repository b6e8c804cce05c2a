// One major cycle must not allocate (the mainframe runs it every 0.1 s). Counted by interposing
// glibc's malloc family in this test program only (count_malloc.hpp); under a sanitizer, which
// owns malloc, the test is skipped.

#include "flatfloor/mainframe/omm.hpp"

#include <gtest/gtest.h>

#include "count_malloc.hpp"

using flatfloor::tests::allocations;

namespace flatfloor::mainframe {
namespace {

TEST(OmmHotPath, MajorCycleDoesNotAllocate) {
#ifndef FLATFLOOR_COUNT_MALLOC
  GTEST_SKIP() << "allocation counting needs glibc without a sanitizer";
#endif
  for (const Integrator integrator : {Integrator::report, Integrator::exact}) {
    MainframeConfig config;
    config.integrator = integrator;
    const long at_start = allocations.load();
    Omm omm(config);
    ASSERT_GT(allocations.load(), at_start) << "the counter does not see Omm's own set-up";
    // A new demand every cycle, so that each integrator's per-demand set-up runs too.
    const BodyDemand demands[] = {
        decode(HandWord(0b000000000001), config.model),
        decode(HandWord(0b010010010010), config.model),
        decode(HandWord(0b100100100101), config.model),
    };
    const long before = allocations.load();
    for (int i = 0; i < 300; ++i) omm.major_cycle(demands[i % 3]);
    EXPECT_EQ(allocations.load() - before, 0) << static_cast<int>(integrator);
    EXPECT_GT(omm.time(), 0.0);
  }
}

}  // namespace
}  // namespace flatfloor::mainframe
