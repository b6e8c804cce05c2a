// The start-up hello: matching ends run, a difference refuses to run on both sides with the value
// named, and nothing else passes before the hello.

#include <gtest/gtest.h>

#include <array>
#include <vector>

#include "flatfloor/link/session.hpp"

namespace flatfloor::link {
namespace {

std::vector<std::uint8_t> bytes_of(const Frame& f) {
  std::array<std::uint8_t, max_frame_bytes> out{};
  return {out.begin(), out.begin() + static_cast<long>(encode_frame(f, out))};
}

Hello hello_of(Role role) {
  Hello h;
  h.role = role;
  return h;
}

TEST(Session, MatchingHellosRun) {
  Session mainframe(hello_of(Role::mainframe));
  Session tom_b(hello_of(Role::tom_b));
  Frame early;
  const auto not_yet = mainframe.prepare(Command{}, early);
  ASSERT_TRUE(not_yet);
  EXPECT_NE(not_yet->message.find("no hello from the peer"), std::string::npos);
  EXPECT_FALSE(tom_b.accept(bytes_of(mainframe.hello())));
  EXPECT_EQ(tom_b.state(), Session::State::running);
  EXPECT_FALSE(mainframe.accept(bytes_of(tom_b.hello())));
  EXPECT_EQ(mainframe.state(), Session::State::running);
  Frame f;
  ASSERT_FALSE(mainframe.prepare(Stop{}, f));
  const auto got = tom_b.accept(bytes_of(f));
  ASSERT_TRUE(got);
  EXPECT_TRUE(std::holds_alternative<Stop>(*got));
}

// A lost hello: TOM-B is running (it heard the mainframe) but the mainframe never got TOM-B's, so
// it says hello again; TOM-B owes an answer. Once telemetry or commands flow nobody owes one, so
// a duplicate hello on a running link starts no ping-pong.
TEST(Session, AHelloIsOwedOnlyWhileThePeerHasSentNothingElse) {
  Session mainframe(hello_of(Role::mainframe));
  Session tom_b(hello_of(Role::tom_b));
  (void)tom_b.hello();  // lost on the line
  const auto first = bytes_of(mainframe.hello());
  tom_b.accept(first);
  EXPECT_EQ(tom_b.state(), Session::State::running);
  EXPECT_TRUE(tom_b.hello_owed());
  const auto answer = bytes_of(tom_b.hello());
  EXPECT_FALSE(tom_b.hello_owed());  // paid
  mainframe.accept(answer);
  EXPECT_EQ(mainframe.state(), Session::State::running);
  EXPECT_TRUE(mainframe.hello_owed());  // it cannot tell yet that TOM-B heard it
  Frame command;
  ASSERT_FALSE(mainframe.prepare(Command{}, command));
  ASSERT_TRUE(tom_b.accept(bytes_of(command)));
  Frame telemetry;
  ASSERT_FALSE(tom_b.prepare(Telemetry{}, telemetry));
  ASSERT_TRUE(mainframe.accept(bytes_of(telemetry)));
  EXPECT_FALSE(mainframe.hello_owed());  // TOM-B talks: it has heard this end
  // The same first hello again (a duplicate on the line) after commands: TOM-B owes nothing.
  tom_b.accept(first);
  EXPECT_FALSE(tom_b.hello_owed());
}

TEST(Session, NothingPassesBeforeTheHello) {
  Session mainframe(hello_of(Role::mainframe));
  Session tom_b(hello_of(Role::tom_b));
  Sender rogue(MessageFormat{});
  Frame f;
  ASSERT_FALSE(rogue.prepare(Command{}, f));
  EXPECT_FALSE(tom_b.accept(bytes_of(f)));
  EXPECT_EQ(tom_b.counters().reject, 1U);
  EXPECT_EQ(tom_b.counters().accepted, 0U);
}

TEST(Session, AMismatchRefusesToRunOnBothSides) {
  Session mainframe(hello_of(Role::mainframe));
  Hello other = hello_of(Role::tom_b);
  other.scale.ul = 10000;  // the SVX listing's scale against the chapter 3 text's
  Session tom_b(other);
  tom_b.accept(bytes_of(mainframe.hello()));
  mainframe.accept(bytes_of(tom_b.hello()));
  EXPECT_EQ(tom_b.state(), Session::State::refused);
  EXPECT_EQ(mainframe.state(), Session::State::refused);
  EXPECT_EQ(mainframe.refusal(),
            "UL (words per metre) differs: mainframe (this end) has 1000, TOM-B (peer) has 10000");
  EXPECT_EQ(tom_b.refusal(),
            "UL (words per metre) differs: TOM-B (this end) has 10000, mainframe (peer) has 1000");
  Frame f;
  const auto error = mainframe.prepare(Command{}, f);
  ASSERT_TRUE(error);
  EXPECT_NE(error->message.find("refused to run: UL"), std::string::npos) << error->message;
  // A later, matching hello does not lift the refusal: the configuration must be fixed first.
  Session fixed(hello_of(Role::tom_b));
  mainframe.accept(bytes_of(fixed.hello()));
  EXPECT_EQ(mainframe.state(), Session::State::refused);
}

}  // namespace
}  // namespace flatfloor::link
