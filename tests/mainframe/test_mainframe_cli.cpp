// The batch interface is a contract for tools outside the project: these tests run the real
// flatfloor-mainframe binary exactly as such a tool would.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <bit>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <sys/stat.h>
#include <sys/wait.h>
#include <vector>

#include "fifo_reader.hpp"
#include "flatfloor/mainframe/batch.hpp"
#include "temp_dir.hpp"

using ::testing::HasSubstr;
using ::testing::Not;

namespace {

const std::filesystem::path source_dir = FLATFLOOR_SOURCE_DIR;
const std::filesystem::path binary = std::filesystem::path(FLATFLOOR_BINARY_DIR) / "bin" /
                                     "flatfloor-mainframe";

using flatfloor::tests::read_text;

std::vector<std::string> lines_of(const std::string& text) {
  std::vector<std::string> lines;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  return lines;
}

std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> fields;
  std::istringstream in(line);
  for (std::string f; std::getline(in, f, ',');) fields.push_back(f);
  return fields;
}

struct Outcome {
  int status;
  std::string out;
  std::string err;
};

class MainframeCli : public flatfloor::tests::TempDirTest {
 protected:
  MainframeCli() : TempDirTest("flatfloor-test-cli") {}

  Outcome run(const std::string& args) {
    const auto out = dir_ / "stdout", err = dir_ / "stderr";
    const auto command = binary.string() + " " + args + " >" + out.string() + " 2>" + err.string();
    const int raw = std::system(command.c_str());
    return {WIFEXITED(raw) ? WEXITSTATUS(raw) : -1, read_text(out), read_text(err)};
  }
};

const std::string header =
    "t,x,y,z,vx,vy,vz,lx,ly,lz,q1,q2,q3,q4,m,cmd_yaw,cmd_x,cmd_y,cmd_z,cmd_pitch,cmd_roll,"
    "cmd_mode";

}  // namespace

TEST_F(MainframeCli, SimulateWritesOneRowPerMajorCycleFromTimeZero) {
  const auto hand = write("HNDSGL.DAT", "100000000000\n1 0 0 0 0 0 0 0 0 0 0 0\n000000000000\n");
  const auto csv = dir_ / "out.csv";
  const auto r = run("simulate --hand " + hand.string() + " --csv " + csv.string());
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("3 major cycles"));
  const auto rows = lines_of(read_text(csv));
  ASSERT_EQ(rows.size(), 5u);  // the header, t = 0, then one row per hand line
  EXPECT_EQ(rows[0], header);
  for (std::size_t k = 1; k < rows.size(); ++k) {
    const auto fields = split(rows[k]);
    ASSERT_EQ(fields.size(), 22u) << rows[k];
    EXPECT_NEAR(std::stod(fields[0]), 0.1 * static_cast<double>(k - 1), 1e-12);
    EXPECT_EQ(fields[21], "1");             // MDLPRM's MODE: position control
    EXPECT_EQ(std::stod(fields[14]), 3282.75);  // S(14), the mass
  }
  // The initial state is at rest at the origin with q = (0, 0, 0, 1).
  const auto first = split(rows[1]);
  for (int i : {1, 2, 3, 4, 5, 6}) EXPECT_EQ(std::stod(first[i]), 0.0);
  EXPECT_EQ(std::stod(first[13]), 1.0);
  // Two cycles of +1 acceleration (0.075 m/s^2 from MDLPRM) then a coast: x grows, vx settles.
  const auto last = split(rows[4]);
  EXPECT_NEAR(std::stod(last[4]), 0.015, 1e-6);
  EXPECT_GT(std::stod(last[1]), 0.0);
}

TEST_F(MainframeCli, RealsAreInTheShortestFormThatReadsBack) {
  const auto hand = write("HNDSGL.DAT", "100000000000\n");
  const auto csv = dir_ / "out.csv";
  ASSERT_EQ(run("simulate --hand " + hand.string() + " --csv " + csv.string()).status, 0);
  const auto second = split(lines_of(read_text(csv))[2]);
  EXPECT_EQ(second[0], "0.1");  // not 0.10000000000000001
  EXPECT_EQ(second[14], "3282.75");
  EXPECT_EQ(second[13], "1");
}

TEST_F(MainframeCli, DatConfigAndIntegratorChoicesAllRun) {
  const auto hand = source_dir / "config/hand/demo.dat";
  for (const std::string& source : {"--dat " + (source_dir / "config/report").string(),
                                   "--config " + (source_dir / "config/mainframe.toml").string()})
    for (const char* integrator : {"report", "exact"}) {
      const auto r = run("simulate " + source + " --hand " + hand.string() + " --csv " +
                         (dir_ / "out.csv").string() + " --integrator " + integrator);
      EXPECT_EQ(r.status, 0) << source << " " << integrator << ": " << r.err;
      EXPECT_THAT(r.out, HasSubstr(std::string("integrator ") + integrator));
      EXPECT_EQ(lines_of(read_text(dir_ / "out.csv")).size(), 202u);
    }
}

TEST_F(MainframeCli, OrbitRateOverrideIsUsed) {
  const auto hand = write("HNDSGL.DAT", "000000000000\n");
  const auto r = run("simulate --hand " + hand.string() + " --csv " + (dir_ / "o.csv").string() +
                     " --orbit-rate 0.001183776");
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("orbit rate 0.001183776 rad/s"));
}

TEST_F(MainframeCli, BadHandLineNamesFileAndLineAndWritesNothing) {
  const auto hand = write("HNDSGL.DAT", "000000000000\n00000000000\n");
  const auto csv = dir_ / "out.csv";
  const auto r = run("simulate --hand " + hand.string() + " --csv " + csv.string());
  EXPECT_EQ(r.status, 1);
  EXPECT_THAT(r.err, HasSubstr(hand.string() + ":2"));
  EXPECT_FALSE(std::filesystem::exists(csv));
}

TEST_F(MainframeCli, BadArgumentsAreRefusedWithAMessage) {
  const auto hand = write("HNDSGL.DAT", "000000000000\n");
  const auto base = "simulate --hand " + hand.string() + " --csv " + (dir_ / "o.csv").string();
  auto r = run(base + " --integrator rk4");
  EXPECT_EQ(r.status, 1);
  EXPECT_THAT(r.err, HasSubstr("--integrator: integrator: expected \"report\" or \"exact\""));
  r = run(base + " --orbit-rate -1");
  EXPECT_EQ(r.status, 1);
  EXPECT_THAT(r.err, HasSubstr("orbit_rate: expected a rate in rad/s >= 0"));
  // Bad command lines are 2, whatever CLI11's own code for the kind of mistake (108, 106, 105).
  r = run(base + " --dat " + source_dir.string() + "/config/report --config x.toml");
  EXPECT_EQ(r.status, 2);
  EXPECT_THAT(r.err, HasSubstr("excludes"));
  r = run("simulate --csv " + (dir_ / "o.csv").string());
  EXPECT_EQ(r.status, 2);
  EXPECT_THAT(r.err, HasSubstr("--hand is required"));
  r = run("svx --mode x --in a.csv --out b.csv");
  EXPECT_EQ(r.status, 2);
  EXPECT_THAT(r.err, HasSubstr("--mode"));
  r = run(base + " --config " + (dir_ / "absent.toml").string());
  EXPECT_EQ(r.status, 1);
  EXPECT_THAT(r.err, HasSubstr("absent.toml: cannot open the file for reading"));
}

TEST_F(MainframeCli, UnwritableCsvIsAnError) {
  const auto hand = write("HNDSGL.DAT", "000000000000\n");
  const auto r = run("simulate --hand " + hand.string() + " --csv " +
                     (dir_ / "no-such-dir" / "o.csv").string());
  EXPECT_EQ(r.status, 1);
  EXPECT_THAT(r.err, HasSubstr("o.csv: cannot create: No such file or directory"));
}

// The CSV goes where the path leads: a FIFO and a symlink stay what they are, and only a regular
// file is replaced (whole, once complete).
TEST_F(MainframeCli, SimulateWritesIntoAFifoAndThroughASymlink) {
  const auto hand = write("HNDSGL.DAT", "100000000000\n000000000000\n");
  const auto fifo = dir_ / "rows";
  flatfloor::tests::FifoReader reader(fifo);
  auto r = run("simulate --hand " + hand.string() + " --csv " + fifo.string());
  const std::string piped = reader.finish();
  EXPECT_EQ(r.status, 0) << r.err;
  EXPECT_TRUE(std::filesystem::is_fifo(fifo)) << "the FIFO was replaced";
  ASSERT_EQ(lines_of(piped).size(), 4u) << piped;
  EXPECT_EQ(lines_of(piped)[0], header);

  std::filesystem::create_directories(dir_ / "results");
  write("results/run.csv", "old\n");
  std::filesystem::create_symlink("results/run.csv", dir_ / "latest.csv");
  r = run("simulate --hand " + hand.string() + " --csv " + (dir_ / "latest.csv").string());
  EXPECT_EQ(r.status, 0) << r.err;
  EXPECT_TRUE(std::filesystem::is_symlink(dir_ / "latest.csv")) << "the symlink was replaced";
  EXPECT_EQ(read_text(dir_ / "results" / "run.csv"), piped);
}

// /dev/full only through a symlink in the test's folder: a writer that replaced its path would
// replace the link, never the device.
TEST_F(MainframeCli, AFullDeviceAndAFullStdoutAreErrors) {
  struct stat st {};
  if (::stat("/dev/full", &st) != 0 || !S_ISCHR(st.st_mode)) GTEST_SKIP() << "no /dev/full";
  const auto hand = write("HNDSGL.DAT", "000000000000\n");
  const auto full = dir_ / "full";
  std::filesystem::create_symlink("/dev/full", full);
  auto r = run("simulate --hand " + hand.string() + " --csv " + full.string());
  EXPECT_EQ(r.status, 1);
  EXPECT_THAT(r.err, HasSubstr(full.string() + ": write failed: No space left on device"));
  EXPECT_THAT(r.out, Not(HasSubstr("wrote")));
  EXPECT_TRUE(std::filesystem::is_symlink(full));
  const auto states = write("states.csv", "s1,s2,s3,s4,s5,s6,s7,s8,s9,s10,s11,s12,s13,s14\n"
                                          "0,0,0,0,0,0,0,0,0,0,0,0,1,1500\n");
  r = run("svx --mode 1 --in " + states.string() + " --out " + full.string());
  EXPECT_EQ(r.status, 1);
  EXPECT_THAT(r.err, HasSubstr(full.string() + ": write failed"));

  // The summary on a stdout that cannot take it; and the CSV itself as "-".
  for (const std::string& csv : {(dir_ / "o.csv").string(), std::string("-")}) {
    const auto err = dir_ / "stderr";
    const std::string command = binary.string() + " simulate --hand " + hand.string() +
                                " --csv " + csv + " >/dev/full 2>" + err.string();
    const int raw = std::system(command.c_str());
    EXPECT_TRUE(WIFEXITED(raw) && WEXITSTATUS(raw) == 1) << csv << ": " << raw;
    EXPECT_THAT(read_text(err), HasSubstr("No space left on device")) << csv;
  }
}

TEST_F(MainframeCli, SvxWritesItsCommandsToStdoutAsDash) {
  const auto states = write("states.csv", "s1,s2,s3,s4,s5,s6,s7,s8,s9,s10,s11,s12,s13,s14\n"
                                          "0,0,0,0,0,0,0,0,0,0,0,0,1,1500\n");
  const auto r = run("svx --mode 1 --in " + states.string() + " --out -");
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_EQ(lines_of(r.out).size(), 2u) << r.out;
  EXPECT_EQ(lines_of(r.out)[0], "cmd_yaw,cmd_x,cmd_y,cmd_z,cmd_pitch,cmd_roll,cmd_mode");
  EXPECT_THAT(r.err, HasSubstr("1 state vectors -> -"));
}

TEST_F(MainframeCli, SvxTurnsStateVectorsIntoCommands) {
  // At rest in the initial attitude, position control puts TOM-B at (a... see SVX): E = (c + l,
  // a, h), so X_M = c + l, and TOM-B's centre sits c + l behind it: X = 0, Y = a, Z = h.
  const auto states = write("states.csv",
                            "s1,s2,s3,s4,s5,s6,s7,s8,s9,s10,s11,s12,s13,s14\n"
                            "0,0,0,0,0,0,0,0,0,0,0,0,1,1500\n"
                            "0,0,0,0,0,0,0,0,0,0,0,0,1,1500\n");
  const auto cmds = dir_ / "cmds.csv";
  const auto r = run("svx --mode 1 --in " + states.string() + " --out " + cmds.string());
  ASSERT_EQ(r.status, 0) << r.err;
  const auto rows = lines_of(read_text(cmds));
  ASSERT_EQ(rows.size(), 3u);
  EXPECT_EQ(rows[0], "cmd_yaw,cmd_x,cmd_y,cmd_z,cmd_pitch,cmd_roll,cmd_mode");
  const auto f = split(rows[2]);
  ASSERT_EQ(f.size(), 7u);
  EXPECT_NEAR(std::stod(f[0]), 0.0, 1e-12);
  EXPECT_NEAR(std::stod(f[1]), 0.0, 1e-12);
  EXPECT_NEAR(std::stod(f[2]), 11.668, 1e-12);
  EXPECT_NEAR(std::stod(f[3]), 2.4384, 1e-12);
  EXPECT_EQ(f[6], "1");
}

TEST_F(MainframeCli, SvxBadStateFileIsAnError) {
  const auto states = write("states.csv", "s1,s2\n1,2\n");
  const auto r = run("svx --mode 0 --in " + states.string() + " --out " +
                     (dir_ / "c.csv").string());
  EXPECT_EQ(r.status, 1);
  EXPECT_THAT(r.err, HasSubstr(states.string()));
}

TEST_F(MainframeCli, EveryCsvFieldIsTheLibrarysRunRowKAfterKMajorCycles) {
  // +1 for one cycle, then two coasts: an off-by-one in the rows would shift every value.
  const auto hand = write("HNDSGL.DAT", "100000000000\n000000000000\n000000000001\n");
  const auto csv = dir_ / "out.csv";
  ASSERT_EQ(run("simulate --hand " + hand.string() + " --csv " + csv.string()).status, 0);
  namespace mf = flatfloor::mainframe;
  const auto expected = mf::simulate(mf::MainframeConfig{}, mf::read_hand_file(hand));
  const auto rows = lines_of(read_text(csv));
  ASSERT_EQ(rows.size(), expected.size() + 1);
  for (std::size_t k = 0; k < expected.size(); ++k) {
    const auto fields = split(rows[k + 1]);
    ASSERT_EQ(fields.size(), 22u);
    const auto& e = expected[k];
    std::vector<double> want{e.t};
    for (double s : e.state.to_array()) want.push_back(s);
    for (double c : {e.command.yaw, e.command.x, e.command.y, e.command.z, e.command.pitch,
                     e.command.roll})
      want.push_back(c);
    // Bit for bit, the sign of a zero included: the shortest form reads back as the same double.
    for (std::size_t i = 0; i < want.size(); ++i)
      EXPECT_EQ(std::bit_cast<std::uint64_t>(std::strtod(fields[i].c_str(), nullptr)),
                std::bit_cast<std::uint64_t>(want[i]))
          << "row " << k << " field " << i << ": '" << fields[i] << "'";
    EXPECT_EQ(fields[21], std::to_string(static_cast<int>(e.command.mode)));
  }
}

TEST_F(MainframeCli, OutOfRangeOrMalformedNumbersAreRefused) {
  const auto hand = write("HNDSGL.DAT", "100000000000\n");
  const auto base = "simulate --hand " + hand.string() + " --csv " + (dir_ / "o.csv").string();
  auto r = run(base + " --orbit-rate 1.3e154");
  EXPECT_EQ(r.status, 1);
  EXPECT_THAT(r.err, HasSubstr("orbit_rate: expected a rate in rad/s >= 0 and <= 10"));
  r = run(base + " --orbit-rate 0x10");
  EXPECT_EQ(r.status, 1);
  EXPECT_THAT(r.err, HasSubstr("--orbit-rate: expected a rate in rad/s as a decimal number"));
  r = run(base + " --dat ''");
  EXPECT_EQ(r.status, 1);
  EXPECT_THAT(r.err, HasSubstr("not a directory"));
  r = run(base + " --config " + dir_.string());
  EXPECT_EQ(r.status, 1);
  EXPECT_THAT(r.err, HasSubstr("is a folder; expected a file"));
  EXPECT_FALSE(std::filesystem::exists(dir_ / "o.csv"));
}

TEST_F(MainframeCli, AFolderAsTheCsvIsRefusedLeavingNoPartialFile) {
  const auto hand = write("HNDSGL.DAT", "000000000000\n");
  std::filesystem::create_directory(dir_ / "taken");
  std::ofstream(dir_ / "taken" / "x") << "keeps the folder non-empty";
  const auto r = run("simulate --hand " + hand.string() + " --csv " + (dir_ / "taken").string());
  EXPECT_EQ(r.status, 1);
  EXPECT_THAT(r.err, HasSubstr("taken: cannot write: Is a directory"));
  for (const auto& entry : std::filesystem::directory_iterator(dir_))
    EXPECT_EQ(entry.path().filename().string().find("taken.partial"), std::string::npos) << entry.path();
}
