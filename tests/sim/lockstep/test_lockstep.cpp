// The lockstep protocol: its lines, and a leader and a follower over real pipes.
#include <fcntl.h>
#include <poll.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <thread>

#include "flatfloor/sim/lockstep.hpp"

namespace {

using namespace flatfloor::sim;
using namespace std::chrono_literals;

struct Pipe {
  int read = -1, write = -1;
  Pipe() {
    int fds[2];
    EXPECT_EQ(::pipe2(fds, O_CLOEXEC), 0);
    read = fds[0];
    write = fds[1];
  }
  ~Pipe() {
    if (read >= 0) ::close(read);
    if (write >= 0) ::close(write);
  }
  void close_write() {
    ::close(write);
    write = -1;
  }
};

TEST(LockstepLines, TickRoundTrip) {
  Tick t;
  t.cycle = 17;
  t.time = 1'700'000'000ns;
  t.counts = {{"mainframe.link_tx", 425}, {"onboard.can_tx", 9}};
  EXPECT_EQ(format_tick(t), "tick 17 1700000000 mainframe.link_tx=425 onboard.can_tx=9");
  const Tick back = parse_tick(format_tick(t));
  EXPECT_FALSE(back.end);
  EXPECT_EQ(back.cycle, 17u);
  EXPECT_EQ(back.time, t.time);
  EXPECT_EQ(back.counts, t.counts);
  EXPECT_TRUE(parse_tick("end").end);
}

TEST(LockstepLines, DoneRoundTrip) {
  const auto [cycle, counts] = parse_done(format_done(3, {{"emu.to_ground", 51}}));
  EXPECT_EQ(cycle, 3u);
  EXPECT_EQ(count_of(counts, "emu.to_ground"), 51u);
  EXPECT_EQ(count_of(counts, "emu.to_vehicle"), 0u);
}

TEST(LockstepLines, BadLinesNameWhatIsWrong) {
  const auto message = [](const std::string& line) {
    try {
      parse_tick(line);
    } catch (const std::runtime_error& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(message("tock 1 0").find("expected 'tick' or 'end'"), std::string::npos);
  EXPECT_NE(message("tick 1").find("expected 'tick CYCLE T_NS"), std::string::npos);
  EXPECT_NE(message("tick -1 0").find("bad count '-1'"), std::string::npos);
  EXPECT_NE(message("tick 1 0 a=b").find("bad count 'b'"), std::string::npos);
  EXPECT_NE(message("tick 1 0 =4").find("expected key=count"), std::string::npos);
  EXPECT_NE(message("tick 1 0 99999999999999999999").find("expected key=count"), std::string::npos);
  EXPECT_NE(message("tick 1 0 k=99999999999999999999").find("out of range"), std::string::npos);
  EXPECT_NE(message("end now").find("unexpected 'now'"), std::string::npos);
  EXPECT_THROW(parse_done("tick 1 0"), std::runtime_error);
}

TEST(LockstepEndpoint, ParsesAndRejects) {
  const Endpoint e = parse_endpoint("onboard:5:6", "--lockstep");
  EXPECT_EQ(e.name, "onboard");
  EXPECT_EQ(e.in_fd, 5);
  EXPECT_EQ(e.out_fd, 6);
  for (const char* bad : {"onboard", "onboard:5", ":5:6", "onboard:x:6", "onboard:5:-6", "on.board:5:6"}) {
    try {
      parse_endpoint(bad, "--lockstep");
      ADD_FAILURE() << bad << " was accepted";
    } catch (const std::invalid_argument& error) {
      EXPECT_NE(std::string(error.what()).find(std::string("--lockstep ") + bad), std::string::npos)
          << error.what();
    }
  }
}

// Two followers ticked in order; the second waits for what the first reported, as the onboard
// waits for the mainframe's bytes.
TEST(LockstepPeers, TotalsFlowFromOneFollowerToTheNext) {
  Pipe to_a, from_a, to_b, from_b;
  std::thread a([&] {
    Follower f({"mainframe", to_a.read, from_a.write});
    std::uint64_t sent = 0;
    for (;;) {
      const Tick t = f.next(5s);
      if (t.end) return;
      sent += 25;
      f.done(t.cycle, {{"link_tx", sent}});
    }
  });
  std::vector<std::uint64_t> seen_by_b;
  std::thread b([&] {
    Follower f({"onboard", to_b.read, from_b.write});
    for (;;) {
      const Tick t = f.next(5s);
      if (t.end) return;
      seen_by_b.push_back(count_of(t.counts, "mainframe.link_tx"));
      f.done(t.cycle, {});
    }
  });
  Leader leader({{"mainframe", from_a.read, to_a.write}, {"onboard", from_b.read, to_b.write}});
  for (std::uint64_t k = 1; k <= 3; ++k) {
    for (std::size_t i = 0; i < leader.size(); ++i) {
      leader.tick(i, k, std::chrono::milliseconds(100 * k));
      // The plant serves its nodes while it waits; here there is nothing else to do.
      pollfd p{leader.done_fd(i), POLLIN, 0};
      while (!leader.poll_done(i, k)) ASSERT_GE(::poll(&p, 1, 5000), 1);
    }
  }
  leader.end_all();
  a.join();
  b.join();
  EXPECT_EQ(seen_by_b, (std::vector<std::uint64_t>{25, 50, 75}));
  EXPECT_EQ(count_of(leader.counts(), "mainframe.link_tx"), 75u);
}

TEST(LockstepPeers, WrongCycleAndForeignKeysAreErrors) {
  Pipe from;
  Pipe to;
  Leader leader({{"emu", from.read, to.write}});
  write_line(from.write, "done 2 emu.to_ground=1");
  pollfd p{from.read, POLLIN, 0};
  ASSERT_EQ(::poll(&p, 1, 5000), 1);
  EXPECT_THROW(leader.poll_done(0, 1), std::runtime_error);
  write_line(from.write, "done 1 onboard.can_tx=1");
  ASSERT_EQ(::poll(&p, 1, 5000), 1);
  EXPECT_THROW(leader.poll_done(0, 1), std::runtime_error);
}

TEST(LockstepPeers, SilenceTimesOutAndADeadPeerIsAnError) {
  Pipe pipe;
  LineReader reader(pipe.read);
  EXPECT_THROW(reader.read_line(20ms), std::runtime_error);
  write_line(pipe.write, "partial line without end");  // a line, then the writer dies
  pipe.close_write();
  EXPECT_EQ(reader.read_line(1s), "partial line without end");
  EXPECT_THROW(reader.read_line(1s), std::runtime_error);
}

}  // namespace
