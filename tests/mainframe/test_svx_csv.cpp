// The CSV files of `flatfloor-mainframe svx`: state vectors in, commands out.

#include "flatfloor/mainframe/svx_csv.hpp"

#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>

namespace flatfloor::mainframe {
namespace {

const std::string kHeader = "s1,s2,s3,s4,s5,s6,s7,s8,s9,s10,s11,s12,s13,s14";

std::vector<StateVector> parse(const std::string& text) {
  std::istringstream in(text);
  return read_state_csv(in, "states.csv");
}

// The message of the InputError that parsing `text` throws.
std::string parse_error(const std::string& text) {
  try {
    parse(text);
  } catch (const InputError& e) {
    return e.what();
  }
  ADD_FAILURE() << "no InputError for:\n" << text;
  return {};
}

void expect_contains(const std::string& message, const std::string& part) {
  EXPECT_NE(message.find(part), std::string::npos) << "'" << part << "' not in: " << message;
}

std::filesystem::path scratch(const std::string& name) {
  return std::filesystem::path(FLATFLOOR_BINARY_DIR) / "tests" / "mainframe" / name;
}

TEST(ReadStateCsv, ReadsRowsInTheReportsOrder) {
  const auto states = parse(kHeader + "\n" +
                            "1,2,3,4,5,6,7,8,9,0.5,-0.5,0.5,0.5,3282.75\n"
                            "-1.5e-3,0,0,0,0,0,0,0,0,0,0,0.13052619222005157,0.99144486137381038,"
                            "+1500\n");
  ASSERT_EQ(states.size(), 2u);
  const std::array<double, 14> first = {1, 2, 3, 4, 5, 6, 7, 8, 9, 0.5, -0.5, 0.5, 0.5, 3282.75};
  EXPECT_EQ(states[0].to_array(), first);
  EXPECT_EQ(states[1].position.x(), -1.5e-3);
  EXPECT_EQ(states[1].quaternion[2], 0.13052619222005157);
  EXPECT_EQ(states[1].quaternion[3], 0.99144486137381038);
  EXPECT_EQ(states[1].mass, 1500.0);
}

TEST(ReadStateCsv, HeaderOnlyIsNoStates) { EXPECT_TRUE(parse(kHeader + "\n").empty()); }

TEST(ReadStateCsv, AcceptsCrLfLineEnds) {
  const auto states = parse(kHeader + "\r\n1,2,3,4,5,6,7,8,9,0,0,0,1,14\r\n");
  ASSERT_EQ(states.size(), 1u);
  EXPECT_EQ(states[0].mass, 14.0);
}

TEST(ReadStateCsv, EmptyInputNamesTheHeader) {
  const std::string m = parse_error("");
  expect_contains(m, "states.csv:1:");
  expect_contains(m, kHeader);
}

TEST(ReadStateCsv, WrongHeaderIsRefused) {
  const std::string m = parse_error("x,y,z\n1,2,3\n");
  expect_contains(m, "states.csv:1:");
  expect_contains(m, "'x,y,z'");
  expect_contains(m, "expected exactly '" + kHeader + "'");
  expect_contains(parse_error("S1,S2,S3,S4,S5,S6,S7,S8,S9,S10,S11,S12,S13,S14\n"), ":1:");
  expect_contains(parse_error(" " + kHeader + "\n"), ":1:");
}

TEST(ReadStateCsv, WrongNumberOfFieldsNamesTheLine) {
  const std::string row = "0,0,0,0,0,0,0,0,0,0,0,0,1,1500\n";
  std::string m = parse_error(kHeader + "\n" + row + "0,0,0,0,0,0,0,0,0,0,0,0,1\n");
  expect_contains(m, "states.csv:3:");
  expect_contains(m, "expected 14 comma-separated fields (s1..s14), found 13");
  m = parse_error(kHeader + "\n" + "0,0,0,0,0,0,0,0,0,0,0,0,1,1500,\n");
  expect_contains(m, "states.csv:2:");
  expect_contains(m, "found 15");
  expect_contains(parse_error(kHeader + "\n" + row + "\n" + row), "states.csv:3: expected 14");
}

TEST(ReadStateCsv, NonNumberNamesLineAndColumn) {
  const std::string m = parse_error(kHeader + "\n" + "0,0,0,0,abc,0,0,0,0,0,0,0,1,1500\n");
  expect_contains(m, "states.csv:2:");
  expect_contains(m, "column 5 (s5)");
  expect_contains(m, "expected a number, got 'abc'");
  expect_contains(parse_error(kHeader + "\n0,0,0,0,0,0,0,0,0,0,0,0,1,\n"), "column 14 (s14)");
  expect_contains(parse_error(kHeader + "\n0,0,0,0,0,0,0,0,0,0,0,0,1,1500x\n"), "'1500x'");
  expect_contains(parse_error(kHeader + "\n0, 1,0,0,0,0,0,0,0,0,0,0,1,1500\n"), "column 2 (s2)");
  expect_contains(parse_error(kHeader + "\n0,0,+-1,0,0,0,0,0,0,0,0,0,1,1500\n"), "'+-1'");
  expect_contains(parse_error(kHeader + "\n0,0,0,0,0,0,0,0,0,0,0,0,1,0x10\n"), "'0x10'");
}

TEST(ReadStateCsv, NanAndInfinityAreRefused) {
  for (const std::string bad : {"nan", "NaN", "inf", "-inf", "infinity"}) {
    const std::string m =
        parse_error(kHeader + "\n0,0,0,0,0,0,0,0,0,0,0," + bad + ",1,1500\n");
    expect_contains(m, "states.csv:2:");
    expect_contains(m, "column 12 (s12)");
    expect_contains(m, "expected a finite number, got '" + bad + "'");
  }
  expect_contains(parse_error(kHeader + "\n1e999,0,0,0,0,0,0,0,0,0,0,0,1,1500\n"),
                  "column 1 (s1): '1e999' is out of the range of a double");
}

// SVX would turn a zero or a huge q into yaw 0 or nonsense without a word; OMM's q stays within
// rounding of a unit quaternion.
TEST(ReadStateCsv, AQuaternionFarFromUnitNamesTheLine) {
  const std::string good = "0,0,0,0,0,0,0,0,0,0,0,0,1,1500\n";
  for (const std::string q : {"0,0,0,0", "1e300,0,0,0", "0,0,1e-3,1e300", "0.5,0.5,0.5,0.6"}) {
    const std::string m = parse_error(kHeader + "\n" + good + "0,0,0,0,0,0,0,0,0," + q + ",1500\n");
    expect_contains(m, "states.csv:3:");
    expect_contains(m, "the quaternion s10..s13 has norm");
    expect_contains(m, "expected a unit quaternion");
  }
  // sin 7.5 deg, cos 7.5 deg as a person types them: within the tolerance.
  EXPECT_EQ(parse(kHeader + "\n0,0,0,0,0,0,0,0,0,0,0,0.130526,0.991445,1500\n").size(), 1u);
}

TEST(ReadStateCsv, FromAFileAndAMissingFile) {
  const auto path = scratch("test_svx_csv_states.csv");
  std::filesystem::create_directories(path.parent_path());
  {
    std::ofstream out(path);
    out << kHeader << "\n0,0,0,0,0,0,0,0,0,0,0,0,1,1500\n0,0,0,0,0,0,0,0,0,0,0,0,1,x\n";
  }
  try {
    read_state_csv(path);
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    expect_contains(e.what(), path.string() + ":3: column 14 (s14)");
  }
  const auto missing = scratch("no_such_states.csv");
  try {
    read_state_csv(missing);
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    expect_contains(e.what(), missing.string() + ": cannot open for reading");
  }
}

TEST(WriteCommandCsv, WritesHeaderShortestRealsAndIntegerMode) {
  std::ostringstream out;
  write_command_csv(out, {{0.1, 0.0, 11.668, 2.4384, -0.5, 1e-20, CommandMode::position},
                          {0.0, -1.0, 2.0, -3.0, -0.0, 1.0 / 3.0, CommandMode::rate}});
  EXPECT_EQ(out.str(),
            "cmd_yaw,cmd_x,cmd_y,cmd_z,cmd_pitch,cmd_roll,cmd_mode\n"
            "0.1,0,11.668,2.4384,-0.5,1e-20,1\n"
            "0,-1,2,-3,-0,0.3333333333333333,0\n");
}

TEST(WriteCommandCsv, ValuesReadBackExactly) {
  const Command c{0.26179938779914941, 0.045007, 11.326148, 2.3851952, 1.0 / 3.0, -2.0 / 7.0,
                  CommandMode::position};
  std::ostringstream out;
  write_command_csv(out, {c});
  std::istringstream in(out.str());
  std::string line;
  std::getline(in, line);
  std::getline(in, line);
  std::istringstream fields(line);
  std::string f;
  std::vector<double> values;
  while (std::getline(fields, f, ',')) values.push_back(std::strtod(f.c_str(), nullptr));
  ASSERT_EQ(values.size(), 7u);
  EXPECT_EQ(values[0], c.yaw);
  EXPECT_EQ(values[1], c.x);
  EXPECT_EQ(values[2], c.y);
  EXPECT_EQ(values[3], c.z);
  EXPECT_EQ(values[4], c.pitch);
  EXPECT_EQ(values[5], c.roll);
  EXPECT_EQ(values[6], 1.0);
}

TEST(WriteCommandCsv, ToAFileAndToAnUnwritablePath) {
  const auto path = scratch("test_svx_csv_commands.csv");
  std::filesystem::create_directories(path.parent_path());
  write_command_csv(path, {{0, 0, 11.668, 2.4384, 0, 0, CommandMode::position}});
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  EXPECT_EQ(text.str(),
            "cmd_yaw,cmd_x,cmd_y,cmd_z,cmd_pitch,cmd_roll,cmd_mode\n"
            "0,0,11.668,2.4384,0,0,1\n");
  const auto bad = scratch("no_such_dir") / "commands.csv";
  try {
    write_command_csv(bad, {});
    FAIL() << "expected std::runtime_error";
  } catch (const std::runtime_error& e) {
    expect_contains(e.what(), bad.string() + ": cannot create");
  }
}

}  // namespace
}  // namespace flatfloor::mainframe
