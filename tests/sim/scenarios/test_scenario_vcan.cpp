// The hold scenario over vcan0 (kernel SocketCAN) instead of the userspace bus: run inside the
// vcan rig (tests/rig/vcan-run, docs/vcan-rig.md), label vcan. Then the vehicle's own binary, the
// aarch64 build's flatfloor-onboard under qemu-aarch64, flies it against the host build's plant,
// mainframe and link emulator, and must fly it exactly as the host build's does.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "run_flatfloor.hpp"
#include "temp_dir.hpp"

namespace flatfloor::sim {
namespace {

namespace fs = std::filesystem;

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

// The summary without what the machine's speed decides.
nlohmann::json figures(nlohmann::json summary) {
  summary.erase("wall_s");
  summary.erase("cpu_s");
  return summary;
}

std::string sorted_lines(const std::string& text) {
  std::vector<std::string> lines;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  std::sort(lines.begin(), lines.end());
  std::string out;
  for (const auto& line : lines) out += line + '\n';
  return out;
}

std::set<std::string> csv_files(const fs::path& run) {
  std::set<std::string> names;
  for (const auto& e : fs::directory_iterator(run / "csv")) names.insert(e.path().filename().string());
  return names;
}

// Lockstep makes a run deterministic, and the aarch64 build computes as the host's does (no FMA
// contraction: cmake/toolchains/aarch64-linux-gnu.cmake), so every figure and every logged sample
// is the host build's, bit for bit (docs/simulation.md, "The vehicle's binary in the loop").
TEST_F(ScenariosOnVcan, TheVehicleBuildFliesTheHoldAsTheHostBuildDoes) {
  const std::string board = FLATFLOOR_AARCH64_ONBOARD;
  ASSERT_EQ(access(board.c_str(), X_OK), 0)
      << board << " is missing: build the vehicle's build first (tools/aarch64-test.sh; "
      << "tools/test.sh does so before the rig)";
  const auto host = testing::run_flatfloor("hold", dir_ / "host", {"--bus", "vcan0"});
  testing::expect_all_passed(host, dir_ / "host");
  const auto vehicle = testing::run_flatfloor(
      "hold", dir_ / "aarch64",
      {"--bus", "vcan0", "--onboard-program", "qemu-aarch64 -L /usr/aarch64-linux-gnu " + board});
  testing::expect_all_passed(vehicle, dir_ / "aarch64");
  std::printf("hold: host build %.1f s wall, aarch64 build under qemu-aarch64 %.1f s wall\n",
              host.summary["wall_s"].get<double>(), vehicle.summary["wall_s"].get<double>());
  EXPECT_EQ(figures(vehicle.summary), figures(host.summary));
  const auto names = csv_files(host.out);
  EXPECT_EQ(csv_files(vehicle.out), names);
  EXPECT_TRUE(names.contains("plant.state.csv")) << "the plant's true state";
  for (const auto& name : names) {
    // The plant's record of the bus: frames from independent senders (the executive, the plant's
    // own nodes) at one simulated instant reach its monitor in the kernel's order, which the
    // processes' speed decides. The same frames at the same simulated times, in any order there.
    const auto read = [&](const fs::path& run) {
      const auto text = tests::read_text(run / "csv" / name);
      return name == "can.csv" ? sorted_lines(text) : text;
    };
    EXPECT_TRUE(read(vehicle.out) == read(host.out))
        << "csv/" << name << " differs between the two builds' flights";
  }
}

}  // namespace
}  // namespace flatfloor::sim
