// Command-sequence files (include/flatfloor/mainframe/command_sequence.hpp) and the checks a
// Flight makes before the link starts: every refusal names the file and line and says what was
// expected.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <chrono>
#include <numbers>
#include <sstream>
#include <string>
#include <string_view>

#include "flatfloor/mainframe/command_sequence.hpp"
#include "flatfloor/mainframe/link_run.hpp"
#include "temp_dir.hpp"

namespace flatfloor::mainframe {
namespace {

using ::testing::HasSubstr;
using namespace std::chrono_literals;

constexpr const char* kHeader = "t,yaw,x,y,z,pitch,roll,mode\n";

// Table 2-2's order, as a hand file writes it: the first digit is bit 1 (std::bitset's string
// constructor would read it as the highest).
HandWord hand_word(std::string_view digits) {
  HandWord word;
  for (std::size_t k = 0; k < word.size(); ++k) word[k] = digits[k] == '1';
  return word;
}

CommandSequence parse(const std::string& text) {
  std::istringstream in(text);
  return read_command_sequence(in, "seq.csv");
}

// The message of the InputError that parsing `text` throws.
std::string refusal(const std::string& text) {
  try {
    parse(text);
  } catch (const InputError& e) {
    return e.what();
  }
  ADD_FAILURE() << "accepted:\n" << text;
  return {};
}

TEST(CommandSequence, ReadsRowsCommentsAndCarriageReturns) {
  const auto s = parse(std::string("# the hold of ch. 4.5\r\n") + kHeader +
                       "0,0.5235987755982988,0.05,0,0,0,0,1\r\n"
                       "# then a rate\n"
                       "2.5,+0.1,-1e-3,2,0.25,-0.125,0.0625,0\n");
  EXPECT_EQ(s.source, "seq.csv");
  ASSERT_EQ(s.entries.size(), 2u);
  EXPECT_EQ(s.entries[0].t, 0ns);
  EXPECT_EQ(s.entries[0].line, 3u);
  EXPECT_EQ(s.entries[0].command,
            (Command{std::numbers::pi / 6, 0.05, 0, 0, 0, 0, CommandMode::position}));
  EXPECT_EQ(s.entries[1].t, 2500ms);
  EXPECT_EQ(s.entries[1].line, 5u);
  EXPECT_EQ(s.entries[1].command, (Command{0.1, -1e-3, 2, 0.25, -0.125, 0.0625, CommandMode::rate}));
}

TEST(CommandSequence, EachRowHoldsFromItsTimeUntilTheNext) {
  const auto s = parse(std::string(kHeader) + "0,0,1,0,0,0,0,1\n0.3,0,2,0,0,0,0,1\n1,0,3,0,0,0,0,1\n");
  EXPECT_EQ(s.in_force(0ns).command.x, 1);
  EXPECT_EQ(s.in_force(299'999'999ns).command.x, 1);
  // 0.3 s is 0.299999999999999989 as a double: the row's time is rounded to whole ns.
  EXPECT_EQ(s.entries[1].t, 300ms);
  EXPECT_EQ(s.in_force(300ms).command.x, 2);
  EXPECT_EQ(s.in_force(999ms).command.x, 2);
  EXPECT_EQ(s.in_force(1s).command.x, 3);
  EXPECT_EQ(s.in_force(std::chrono::hours(1000)).command.x, 3);
  EXPECT_EQ(s.in_force(-1ns).command.x, 1);
}

TEST(CommandSequence, EveryRefusalNamesTheFileAndLine) {
  const std::string h = kHeader;
  const std::string ok = "0,0,0,0,0,0,0,1\n";
  const std::pair<std::string, std::string> cases[] = {
      {"", "seq.csv:1: no header; expected 't,yaw,x,y,z,pitch,roll,mode'"},
      {"# only a comment\n", "seq.csv:2: no header"},
      {"t,x,y\n", "seq.csv:1: header is 't,x,y'; expected exactly 't,yaw,x,y,z,pitch,roll,mode'"},
      {"t, yaw,x,y,z,pitch,roll,mode\n", "seq.csv:1: header is"},
      {h, "seq.csv:2: no command rows; expected at least one, at t = 0"},
      {h + ok + "\n" + ok, "seq.csv:3: blank line"},
      {h + "0,0,0,0,0,0,1\n", "seq.csv:2: expected 8 comma-separated fields"},
      {h + "0,0,0,0,0,0,0,1,\n", "seq.csv:2: expected 8 comma-separated fields"},
      {h + "0,0,abc,0,0,0,0,1\n", "seq.csv:2: column 3 (x): expected a number, got 'abc'"},
      {h + "0,0,0, 1,0,0,0,1\n", "seq.csv:2: column 4 (y): expected a number, got ' 1'"},
      {h + "0,0,0,0,,0,0,1\n", "seq.csv:2: column 5 (z): expected a number, got ''"},
      {h + "0,nan,0,0,0,0,0,1\n", "seq.csv:2: column 2 (yaw): expected a finite number, got 'nan'"},
      {h + "0,0,0,0,0,inf,0,1\n", "seq.csv:2: column 6 (pitch): expected a finite number"},
      {h + "0,0,0,0,0,0,1e999,1\n", "seq.csv:2: column 7 (roll): '1e999' is out of the range"},
      {h + "0,0,0,0,0,0,0,3\n",
       "seq.csv:2: column 8 (mode): expected 1 (position), 0 (rate) or 2 (an ACE firing), got '3'"},
      {h + "0,0,0,0,0,0,0,position\n", "seq.csv:2: column 8 (mode)"},
      {h + "0.1,0,0,0,0,0,0,1\n", "seq.csv:2: the first row is at t = 0.1 s; expected 0"},
      {h + "-1,0,0,0,0,0,0,1\n", "seq.csv:2: column 1 (t): -1 s is outside 0 .. 1e+09 s"},
      {h + ok + "2e9,0,0,0,0,0,0,1\n", "seq.csv:3: column 1 (t): 2e9 s is outside"},
      {h + ok + "1,0,0,0,0,0,0,1\n# note\n1,0,0,0,0,0,0,1\n",
       "seq.csv:5: t = 1 s is not after the previous row's (line 3, 1 s)"},
      {h + ok + "1,0,0,0,0,0,0,1\n0.5,0,0,0,0,0,0,1\n", "seq.csv:4: t = 0.5 s is not after"},
      // Distinct decimals that round to the same ns are the same time.
      {h + ok + "1e-10,0,0,0,0,0,0,1\n", "seq.csv:3: t = 1e-10 s is not after"},
  };
  for (const auto& [text, expected] : cases) {
    EXPECT_THAT(refusal(text), HasSubstr(expected)) << text;
  }
}

class CommandSequenceFiles : public tests::TempDirTest {
 protected:
  CommandSequenceFiles() : TempDirTest("flatfloor-test-command-sequence") {}
};

TEST_F(CommandSequenceFiles, TheFileIsNamedInItsErrors) {
  const auto file = write("bad.csv", std::string(kHeader) + "0,0,0,0,0,0,0,7\n");
  EXPECT_THROW(
      {
        try {
          read_command_sequence(file);
        } catch (const InputError& e) {
          EXPECT_THAT(e.what(), HasSubstr(file.string() + ":2: column 8 (mode)"));
          throw;
        }
      },
      InputError);
  EXPECT_THROW(read_command_sequence(dir_ / "missing.csv"), InputError);
  EXPECT_THROW(read_command_sequence(dir_), InputError);
}

TEST(CommandSequence, TheShippedFilesRead) {
  const std::filesystem::path dir = std::filesystem::path(FLATFLOOR_SOURCE_DIR) / "config" / "commands";
  const auto hold = read_command_sequence(dir / "hold.csv");
  ASSERT_EQ(hold.entries.size(), 1u);
  // Ch. 4.5 as the issue states it: +5 cm along x and a 30 degree yaw, held.
  EXPECT_EQ(hold.entries[0].command,
            (Command{30 * std::numbers::pi / 180, 0.05, 0, 0, 0, 0, CommandMode::position}));
  const link::LinkConfig link;
  for (const char* name : {"hold.csv", "edge.csv"}) {
    EXPECT_NO_THROW(Flight::sequence(read_command_sequence(dir / name), link, "defaults")) << name;
  }
}

// What the link's codec would refuse is refused when the file is loaded, not mid-run.
std::string flight_refusal(const std::string& text, const link::LinkConfig& link) {
  try {
    Flight::sequence(parse(text), link, "link.toml");
  } catch (const InputError& e) {
    return e.what();
  }
  ADD_FAILURE() << "accepted:\n" << text;
  return {};
}

TEST(Flight, ASequenceOutOfTheWordsRangeIsRefusedAtLoad) {
  link::LinkConfig link;  // UL = 1000: +/-32.767 m
  const std::string h = std::string(kHeader) + "0,0,0,0,0,0,0,1\n";
  EXPECT_THAT(flight_refusal(h + "1,0,32.768,0,0,0,0,1\n", link),
              HasSubstr("seq.csv:3: the command at t = 1 s cannot be sent: command word 2 (x) = "
                        "32.768 m does not fit a 16-bit word at UL = 1000"));
  EXPECT_NO_THROW(Flight::sequence(parse(h + "1,0,32.767,-32.768,0,0,0,1\n"), link, "l"));
  link.format.scale.ul = 10000;
  EXPECT_THAT(flight_refusal(h + "1,0,0,3.3,0,0,0,1\n", link),
              HasSubstr("seq.csv:3: the command at t = 1 s cannot be sent: command word 3 (y)"));
  // Rates are not wrapped: 4 rad/s of yaw rate is 40000 words at UA = 10000.
  link = {};
  link.mode = CommandMode::rate;
  EXPECT_THAT(flight_refusal(std::string(kHeader) + "0,4,0,0,0,0,0,0\n", link),
              HasSubstr("seq.csv:2: the command at t = 0 s cannot be sent: command word 1 (yaw rate)"));
}

TEST(Flight, EveryRowMustBeInTheLinksMode) {
  const link::LinkConfig position;
  EXPECT_THAT(flight_refusal(std::string(kHeader) + "0,0,0,0,0,0,0,1\n1,0,0,0,0,0,0,0\n", position),
              HasSubstr("seq.csv:3: mode 0 (rate) but the link's command_mode is position "
                        "(link.toml)"));
}

TEST(Flight, AceFiringsMayComeInEitherModeAndAreCheckedAgainstTheirWords) {
  // A still, a 2 s firing along x, a coast: the rows of an ACE run (docs/calibration.md).
  const std::string ace = std::string(kHeader) + "0,0,0,0,0,0,0,2\n5,0,2.0,0,0,0,0,2\n10,0,0,0,0,0,0,2\n";
  EXPECT_NO_THROW(Flight::sequence(parse(ace), link::LinkConfig{}, "l"));
  link::LinkConfig rate;
  rate.mode = CommandMode::rate;
  EXPECT_NO_THROW(Flight::sequence(parse(ace), rate, "l"));
  EXPECT_THAT(flight_refusal(std::string(kHeader) + "0,0,0,0,0.1,0,0,2\n", link::LinkConfig{}),
              HasSubstr("seq.csv:2: the command at t = 0 s cannot be sent: ACE command word 4 (z)"));
}

TEST(Flight, ASequenceHoldsItsLastRowForEver) {
  auto flight =
      Flight::sequence(parse(std::string(kHeader) + "0,0,1,0,0,0,0,1\n1,0,2,0,0,0,0,1\n"), {}, "l");
  EXPECT_FALSE(flight.runs_omm());
  EXPECT_EQ(flight.next(0ns)->command.x, 1);
  EXPECT_EQ(flight.next(std::chrono::hours(24))->command.x, 2);
  EXPECT_EQ(flight.next(1s)->state, nullptr);
}

TEST(Flight, AHandScriptFliesSimulatesRowsThenEnds) {
  const MainframeConfig config;
  const std::vector<HandWord> words = {hand_word("100000000000"), hand_word("000000000010")};
  auto flight = Flight::hand(config, "mf.toml", words, "hand.dat", {}, "l");
  EXPECT_TRUE(flight.runs_omm());
  const auto rows = simulate(config, words);
  for (const auto& row : rows) {
    const auto step = flight.next(0ns);
    ASSERT_TRUE(step);
    EXPECT_EQ(step->command, row.command);
    ASSERT_NE(step->state, nullptr);
    EXPECT_EQ(step->state->to_array(), row.state.to_array());
  }
  EXPECT_FALSE(flight.next(0ns));
}

std::string hand_refusal(const MainframeConfig& config, std::span<const HandWord> words,
                         const link::LinkConfig& link) {
  try {
    Flight::hand(config, "mf.toml", words, "hand.dat", link, "link.toml");
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  ADD_FAILURE() << "accepted";
  return {};
}

TEST(Flight, AHandScriptMustAgreeWithTheLinkAndFitItsWords) {
  const std::vector<HandWord> words(3, hand_word("000000000000"));
  MainframeConfig config;
  config.model.mode = 0;
  EXPECT_THAT(hand_refusal(config, words, {}),
              HasSubstr("mf.toml: mdlprm.mode 0 makes SVX send rate commands, but the link's "
                        "command_mode is position (link.toml)"));
  config = {};
  config.model.major_cycle = 0.05;
  EXPECT_THAT(hand_refusal(config, words, {}),
              HasSubstr("mf.toml: mdlprm.major_cycle is 0.05 s but the link's major cycle is 0.1 s "
                        "(link.toml)"));
  // At UL = 10000 a word holds +/-3.2767 m: SVX's Y = a = 11.668 m at the start does not fit.
  link::LinkConfig fine;
  fine.format.scale.ul = 10000;
  EXPECT_THAT(hand_refusal({}, words, fine),
              HasSubstr("mf.toml: the initial state (INITCON): the command at t = 0 s cannot be "
                        "sent: command word 3 (y) = 11.668 m"));
  // A 1 m/s^2 push from 3.2 m: 3.205, 3.22, 3.245, then 3.28 m at hand line 4 is out of range.
  config = {};
  config.svx.a = 0.0;
  config.svx.h = 0.0;
  config.svx.c = 0.0;
  config.svx.l = 0.0;
  config.initial.position = {3.2, 0.0, 0.0};
  config.model.acceleration = {1.0, 1.0, 1.0};
  const std::vector<HandWord> push(5, hand_word("100000000000"));
  EXPECT_THAT(hand_refusal(config, push, fine),
              HasSubstr("hand.dat:4: the command at t = 0.4 s cannot be sent: command word 2 (x)"));
}

}  // namespace
}  // namespace flatfloor::mainframe
