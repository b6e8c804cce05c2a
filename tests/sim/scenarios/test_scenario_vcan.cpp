// The hold scenario over vcan0 (kernel SocketCAN) instead of the userspace bus: run inside the
// vcan rig (tests/rig/vcan-run, docs/vcan-rig.md), label vcan.
#include <gtest/gtest.h>

#include "run_flatfloor.hpp"
#include "temp_dir.hpp"

namespace flatfloor::sim {
namespace {

class ScenariosOnVcan : public tests::TempDirTest {
 protected:
  ScenariosOnVcan() : TempDirTest("flatfloor-scenario-vcan") {}
};

TEST_F(ScenariosOnVcan, HoldSettlesAndHolds) {
  const auto run = testing::run_flatfloor("hold", dir_, {"--bus", "vcan0"});
  testing::expect_all_passed(run, dir_);
  EXPECT_EQ(run.summary["outcome"], "complete");
  EXPECT_LE(run.summary["worst_after_settling"]["position_m"].get<double>(), 0.005);
}

}  // namespace
}  // namespace flatfloor::sim
