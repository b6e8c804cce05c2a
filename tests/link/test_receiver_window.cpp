// The sequence window and the hello: only the first hello sets the window; a delayed, duplicated or
// replayed hello afterwards is stale like any old frame and cannot reopen the window to commands
// already accepted (the emulator's reorder fault delivers exactly such hellos, since TOM-B sends one
// every major cycle while it waits).

#include <gtest/gtest.h>

#include <array>
#include <vector>

#include "flatfloor/link/session.hpp"

namespace flatfloor::link {
namespace {

using Bytes = std::vector<std::uint8_t>;

Bytes bytes_of(const Frame& f) {
  std::array<std::uint8_t, max_frame_bytes> out{};
  return {out.begin(), out.begin() + static_cast<long>(encode_frame(f, out))};
}

Hello hello_of(Role role) {
  Hello h;
  h.role = role;
  return h;
}

Command command_with_x(double x) {
  Command c;
  c.x = x;
  return c;
}

// A running pair; the mainframe's hello went out as seq 0.
struct Pair {
  Session mainframe{hello_of(Role::mainframe)};
  Session tom_b{hello_of(Role::tom_b)};
  Bytes mainframe_hello;

  Pair() {
    mainframe_hello = bytes_of(mainframe.hello());
    tom_b.accept(mainframe_hello);
    mainframe.accept(bytes_of(tom_b.hello()));
  }
  // Commands numbered 1..n after the hello.
  std::vector<Bytes> commands(int n) {
    std::vector<Bytes> out;
    for (int i = 1; i <= n; ++i) {
      Frame f;
      EXPECT_FALSE(mainframe.prepare(command_with_x(0.001 * i), f));
      out.push_back(bytes_of(f));
    }
    return out;
  }
};

TEST(ReceiverWindow, AReplayedHelloDoesNotReopenTheWindow) {
  Pair p;
  ASSERT_EQ(p.tom_b.state(), Session::State::running);
  const auto commands = p.commands(5);
  for (const auto& c : commands) ASSERT_TRUE(p.tom_b.accept(c));
  EXPECT_EQ(p.tom_b.counters().accepted, 6U);  // the hello and five commands

  EXPECT_FALSE(p.tom_b.accept(p.mainframe_hello));
  EXPECT_FALSE(p.tom_b.accept(commands[2]));  // command 3
  EXPECT_EQ(p.tom_b.counters().duplicate, 2U);
  EXPECT_EQ(p.tom_b.counters().accepted, 6U);
  EXPECT_EQ(p.tom_b.state(), Session::State::running);

  // The link goes on where it was.
  Frame next;
  ASSERT_FALSE(p.mainframe.prepare(command_with_x(0.5), next));
  const auto got = p.tom_b.accept(bytes_of(next));
  ASSERT_TRUE(got);
  EXPECT_DOUBLE_EQ(std::get<Command>(*got).x, 0.5);
  EXPECT_EQ(p.tom_b.counters().seq_gap, 0U);
}

TEST(ReceiverWindow, HellosDelayedFromTheWaitingPeriodAreStale) {
  Session mainframe(hello_of(Role::mainframe));
  Session tom_b(hello_of(Role::tom_b));
  // TOM-B waits three major cycles, one hello each (seq 0, 1, 2); the reorder fault delivers the
  // last one first.
  const Bytes h0 = bytes_of(tom_b.hello());
  const Bytes h1 = bytes_of(tom_b.hello());
  const Bytes h2 = bytes_of(tom_b.hello());
  EXPECT_FALSE(mainframe.accept(h2));
  ASSERT_EQ(mainframe.state(), Session::State::running);
  EXPECT_FALSE(mainframe.accept(h0));
  EXPECT_FALSE(mainframe.accept(h1));
  EXPECT_EQ(mainframe.counters().duplicate, 2U);
  EXPECT_EQ(mainframe.counters().accepted, 1U);
}

TEST(ReceiverWindow, ANewerHelloWhileRunningIsCheckedAndMovesTheWindowOn) {
  Pair p;
  const auto commands = p.commands(2);
  for (const auto& c : commands) ASSERT_TRUE(p.tom_b.accept(c));
  EXPECT_FALSE(p.tom_b.accept(bytes_of(p.mainframe.hello())));  // seq 3
  EXPECT_EQ(p.tom_b.state(), Session::State::running);
  EXPECT_FALSE(p.tom_b.accept(commands[1]));  // seq 2: older than the hello
  EXPECT_EQ(p.tom_b.counters().duplicate, 1U);
  EXPECT_EQ(p.tom_b.counters().accepted, 4U);
}

// The documented rule for a restart: a restarted end numbers from 0 again, which a running peer
// cannot tell from a replay, so a restart of either end is a new session on both ends.
TEST(ReceiverWindow, ARestartedMainframeIsANewSessionOnBothEnds) {
  Pair p;
  for (const auto& c : p.commands(5)) ASSERT_TRUE(p.tom_b.accept(c));

  Session restarted(hello_of(Role::mainframe));
  const Bytes restarted_hello = bytes_of(restarted.hello());  // seq 0 again
  EXPECT_FALSE(p.tom_b.accept(restarted_hello));
  EXPECT_EQ(p.tom_b.counters().duplicate, 1U);

  // TOM-B restarted with it: its new session takes the first hello whatever its number.
  Session tom_b(hello_of(Role::tom_b));
  EXPECT_FALSE(tom_b.accept(restarted_hello));
  ASSERT_EQ(tom_b.state(), Session::State::running);
  restarted.accept(bytes_of(tom_b.hello()));
  ASSERT_EQ(restarted.state(), Session::State::running);
  Frame f;
  ASSERT_FALSE(restarted.prepare(command_with_x(0.25), f));
  const auto got = tom_b.accept(bytes_of(f));
  ASSERT_TRUE(got);
  EXPECT_DOUBLE_EQ(std::get<Command>(*got).x, 0.25);
  EXPECT_EQ(tom_b.counters().duplicate, 0U);
}

}  // namespace
}  // namespace flatfloor::link
