// flatfloor-onboard --lockstep: the link waits for exactly the bytes its peer reported, and the
// plant's ticks run one major cycle each, answered with the executive's totals.
#include <fcntl.h>
#include <poll.h>
#include <pty.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <array>
#include <thread>
#include <vector>

#include "flatfloor/link/serial_framing.hpp"
#include "flatfloor/onboard/lockstep_driver.hpp"
#include "flatfloor/onboard/periodic_loop.hpp"

namespace {

using namespace flatfloor;
using namespace flatfloor::onboard;
using namespace std::chrono_literals;

struct Pty {
  int master = -1;
  std::string slave;
  Pty() {
    int slave_fd = -1;
    std::array<char, 64> name{};
    EXPECT_EQ(::openpty(&master, &slave_fd, name.data(), nullptr, nullptr), 0);
    ::close(slave_fd);
    slave = name.data();
  }
  ~Pty() { ::close(master); }
};

struct Frames final : FrameSink {
  std::vector<std::vector<std::uint8_t>> got;
  void on_frame(std::span<const std::uint8_t> bytes) override { got.emplace_back(bytes.begin(), bytes.end()); }
};

std::vector<std::uint8_t> serial_bytes(std::uint16_t seq) {
  link::Frame f;
  f.type = link::MessageType::command;
  f.seq = seq;
  f.words = {1, 2, 3, 4, 5, 6, 1};
  std::array<std::uint8_t, link::max_serial_bytes> out{};
  const std::size_t n = link::encode_serial(f, out);
  return {out.begin(), out.begin() + static_cast<std::ptrdiff_t>(n)};
}

TEST(LockstepSerial, PollWaitsForEveryByteThePeerWrote) {
  Pty pty;
  SerialTransport serial(link::SerialConfig{pty.slave}, 100ms);
  LockstepSerial link(serial, 2s);
  const auto one = serial_bytes(1);
  const auto two = serial_bytes(2);
  // The peer wrote two frames, but only the first has reached the line when the cycle starts.
  ASSERT_EQ(::write(pty.master, one.data(), one.size()), static_cast<ssize_t>(one.size()));
  link.expect(one.size() + two.size());
  std::thread late([&] {
    // Not a synchronising sleep: the test needs the second frame to arrive while poll waits.
    std::this_thread::sleep_for(50ms);
    ASSERT_EQ(::write(pty.master, two.data(), two.size()), static_cast<ssize_t>(two.size()));
  });
  Frames frames;
  link.poll(frames);
  late.join();
  EXPECT_EQ(frames.got.size(), 2u);
  EXPECT_EQ(serial.bytes_read(), one.size() + two.size());
}

TEST(LockstepSerial, APeerThatNeverWritesIsAnErrorNamingTheTotals) {
  Pty pty;
  SerialTransport serial(link::SerialConfig{pty.slave}, 100ms);
  LockstepSerial link(serial, 30ms);
  link.expect(25);
  Frames frames;
  try {
    link.poll(frames);
    FAIL() << "no error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("the link brought 0 bytes, the peer wrote 25"),
              std::string::npos)
        << e.what();
  }
}

struct Pipe {
  int r = -1, w = -1;
  Pipe() {
    int fds[2];
    EXPECT_EQ(::pipe2(fds, O_CLOEXEC), 0);
    r = fds[0];
    w = fds[1];
  }
  ~Pipe() {
    ::close(r);
    ::close(w);
  }
};

// The executive's stand-in: one major cycle per period on the lockstep clock, as run_onboard
// does, each cycle "sending" 25 bytes and 3 CAN frames.
struct Cycles {
  LockstepClock& clock;
  std::atomic<bool>& terminate;
  std::atomic<bool> finished{false};
  std::atomic<std::uint64_t> cycles{0};
  std::uint64_t stop_after = 0;  // 0: run until terminated
  void run() {
    PeriodicLoop loop(clock, 100ms);
    for (;;) {
      loop.wait_for_next_cycle();
      if (terminate) break;
      ++cycles;
      if (stop_after != 0 && cycles == stop_after) break;
    }
    finished = true;
  }
};

struct Rig {
  Pty pty;
  SerialTransport serial{link::SerialConfig{pty.slave}, 100ms};
  LockstepSerial link{serial, 2s};
  LockstepClock clock;
  std::atomic<bool> terminate{false};
  Cycles cycles{clock, terminate};
  Pipe ticks, answers;
  sim::LineReader reader{answers.r};
  LockstepPorts ports{link, "mainframe.link_tx", [this] { return cycles.cycles * 25; },
                      [this] { return cycles.cycles * 3; }};
};

TEST(DriveLockstep, EachTickRunsOneMajorCycleAndAnswersTheTotals) {
  Rig rig;
  std::thread executive;
  std::thread driver([&] {
    sim::Follower follower({"onboard", rig.ticks.r, rig.answers.w});
    drive_lockstep(follower, rig.ports, rig.clock, rig.terminate, rig.cycles.finished,
                   [&] { executive = std::thread([&] { rig.cycles.run(); }); });
  });
  for (std::uint64_t k = 1; k <= 3; ++k) {
    sim::write_line(rig.ticks.w, "tick " + std::to_string(k) + ' ' + std::to_string(k * 100'000'000));
    EXPECT_EQ(rig.reader.read_line(5s),
              "done " + std::to_string(k) + " onboard.can_tx=" + std::to_string(3 * k) +
                  " onboard.link_tx=" + std::to_string(25 * k));
  }
  sim::write_line(rig.ticks.w, "end");
  driver.join();
  executive.join();
  EXPECT_TRUE(rig.terminate);
  EXPECT_EQ(rig.cycles.cycles, 3u);
}

TEST(DriveLockstep, ARunThatEndsInsideACycleAnswersItWithTheFinalTotals) {
  Rig rig;
  rig.cycles.stop_after = 2;  // a stop command in the second cycle
  std::thread executive;
  std::thread driver([&] {
    sim::Follower follower({"onboard", rig.ticks.r, rig.answers.w});
    drive_lockstep(follower, rig.ports, rig.clock, rig.terminate, rig.cycles.finished,
                   [&] { executive = std::thread([&] { rig.cycles.run(); }); });
  });
  sim::write_line(rig.ticks.w, "tick 1 100000000");
  EXPECT_EQ(rig.reader.read_line(5s), "done 1 onboard.can_tx=3 onboard.link_tx=25");
  sim::write_line(rig.ticks.w, "tick 2 200000000");
  EXPECT_EQ(rig.reader.read_line(5s), "done 2 onboard.can_tx=6 onboard.link_tx=50");
  driver.join();  // returned without waiting for another tick
  executive.join();
  EXPECT_FALSE(rig.terminate);
}

}  // namespace
