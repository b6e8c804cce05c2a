// The plant's run log: the bus's frames of one instant reach its monitor in an order the
// scheduler chooses; they are logged in CAN-id order, so a lockstep run's log is the same bytes
// whichever way they came.
#include <gtest/gtest.h>

#include <vector>

#include "flatfloor/log/log.hpp"
#include "run_log.hpp"
#include "temp_dir.hpp"

namespace flatfloor::plant {
namespace {

class RunLogs : public tests::TempDirTest {
 protected:
  RunLogs() : TempDirTest("flatfloor-plant-run-log") {}
};

can::Frame frame(std::uint32_t id, std::uint8_t byte) {
  can::Frame f;
  f.id = id;
  f.dlc = 1;
  f.data[0] = byte;
  return f;
}

TEST_F(RunLogs, TheFramesOfOneInstantAreLoggedInIdOrderWhateverTheirArrival) {
  // The same frames at t = 0.1 s in two orders (the host's 0x211 twice, in its own order), then
  // one at 0.2 s.
  const std::vector<std::vector<can::Frame>> arrivals = {
      {frame(0x80, 0), frame(0x211, 1), frame(0x191, 2), frame(0x211, 3)},
      {frame(0x191, 2), frame(0x211, 1), frame(0x211, 3), frame(0x80, 0)}};
  for (std::size_t run = 0; run < arrivals.size(); ++run) {
    RunLog log((dir_ / ("run" + std::to_string(run) + ".fflog")).string(),
               log::loop_log_options(true));
    for (const auto& f : arrivals[run]) log.frame(100'000'000, f);
    log.frame(200'000'000, frame(0x80, 9));
    log.flush();
  }
  std::vector<std::vector<double>> ids(2);
  for (std::size_t run = 0; run < 2; ++run) {
    log::Reader reader((dir_ / ("run" + std::to_string(run) + ".fflog")).string());
    while (const auto s = reader.next())
      if (reader.streams()[s->stream].name == "can") ids[run].push_back(s->values[0] * 16 + s->bytes.at(0));
  }
  const std::vector<double> expected = {0x80 * 16 + 0, 0x191 * 16 + 2, 0x211 * 16 + 1, 0x211 * 16 + 3,
                                        0x80 * 16 + 9};
  EXPECT_EQ(ids[0], expected);
  EXPECT_EQ(ids[1], expected);
}

}  // namespace
}  // namespace flatfloor::plant
