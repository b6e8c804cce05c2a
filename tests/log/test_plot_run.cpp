// tools/plot_run.py on the CSVs of a small synthetic run, converted by write_csvs as a real run's
// would be: both PNGs for a full run; for missing streams, columns or a malformed CSV, the plots
// that can be made, a warning naming what is left out, and no traceback.

#include <gtest/gtest.h>

#include <sys/wait.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <numbers>
#include <string>
#include <vector>

#include "flatfloor/log/log.hpp"
#include "temp_dir.hpp"

namespace flatfloor::log {
namespace {

// Debian's python3-matplotlib is for /usr/bin/python3; a python3 earlier on PATH (pyenv, a venv)
// may not have it.
const std::string& python_with_matplotlib() {
  static const std::string found = [] {
    for (const std::string candidate : {"python3", "/usr/bin/python3"}) {
      if (std::system((candidate + " -c 'import matplotlib' >/dev/null 2>&1").c_str()) == 0) return candidate;
    }
    return std::string();
  }();
  return found;
}

std::vector<Column> columns(std::initializer_list<std::pair<const char*, const char*>> list) {
  std::vector<Column> out;
  for (const auto& [name, unit] : list) out.push_back({name, unit});
  return out;
}

class PlotRun : public tests::TempDirTest {
 protected:
  PlotRun() : TempDirTest("flatfloor-test-plot-run") {}

  void SetUp() override {
    TempDirTest::SetUp();
    if (python_with_matplotlib().empty()) GTEST_SKIP() << "no python3 that imports matplotlib";
  }

  // 30 s at 10 Hz of the report's Figure 3-9: a circle on the floor, the heading turning with it;
  // the mainframe switches to rate mode for the last 5 s. Only the streams named are logged.
  void make_run(const std::vector<std::string>& streams) {
    const auto wanted = [&](const std::string& name) {
      return std::find(streams.begin(), streams.end(), name) != streams.end();
    };
    const std::string log_path = (dir_ / "run.fflog").string();
    {
      Writer writer(log_path, "flatfloor-test");
      std::vector<Column> counter_columns;
      for (int c = 1; c <= 40; ++c) counter_columns.push_back({"ch" + std::to_string(c), "count"});
      const StreamId state = writer.declare(
          {"plant.state",
           columns({{"x", "m"}, {"y", "m"}, {"yaw", "rad"}, {"vx", "m/s"}, {"vy", "m/s"},
                    {"yaw_rate", "rad/s"}, {"z", "m"}, {"pitch", "rad"}, {"roll", "rad"}, {"mass", "kg"},
                    {"propellant", "kg"}}),
           false});
      const StreamId command = writer.declare(
          {"mainframe.command",
           columns({{"yaw", "rad"}, {"x", "m"}, {"y", "m"}, {"z", "m"}, {"pitch", "rad"}, {"roll", "rad"},
                    {"mode", ""}}),
           false});
      const StreamId counters = writer.declare({"plant.counters", counter_columns, false});
      const StreamId dacs =
          writer.declare({"plant.dacs", columns({{"z", "count"}, {"pitch", "count"}, {"roll", "count"}})});
      for (int k = 0; k <= 300; ++k) {
        const std::int64_t t = k * 100'000'000LL;
        const double a = 0.02 * k;
        const double x = 3 * std::cos(a);
        const double y = 3 * std::sin(a);
        // One NaN sample, as a log may hold: the plots must go round it.
        const double wrapped = std::remainder(a + std::numbers::pi / 2, 2 * std::numbers::pi);
        const double yaw = k == 100 ? std::nan("") : wrapped;
        const double s[] = {x, y, yaw, 0, 0, 0.2, 0.3, 0, 0, 1360.5, 20 - 0.01 * k};
        if (wanted("plant.state")) writer.write(state, t, s);
        const bool rate = k > 250;
        const double c[] = {a + std::numbers::pi / 2, rate ? 0.1 : x + 0.02, rate ? 0.0 : y - 0.02, 0.3, 0, 0,
                            rate ? 0.0 : 1.0};
        if (wanted("mainframe.command")) writer.write(command, t, c);
        std::vector<double> loads(40, 0.0);
        loads[static_cast<std::size_t>(k % 24)] = 1000.0 + k;
        if (wanted("plant.counters")) writer.write(counters, t, loads);
        const double d[] = {2048.0 + k, 2048.0 - k, 2048.0};
        if (wanted("plant.dacs")) writer.write(dacs, t, d);
      }
    }
    std::string warning;
    write_csvs(log_path, csv_dir().string(), warning);
    ASSERT_EQ(warning, "");
    for (const char* name : {"plant.state", "mainframe.command", "plant.counters", "plant.dacs"}) {
      if (!wanted(name)) std::filesystem::remove(csv_dir() / (std::string(name) + ".csv"));
    }
  }

  // The script's exit status; its stderr goes to errors_.
  int plot() {
    const std::string command = python_with_matplotlib() + " '" FLATFLOOR_SOURCE_DIR "/tools/plot_run.py' '" +
                                csv_dir().string() + "' '" + out_dir().string() + "' >/dev/null 2>'" +
                                (dir_ / "stderr").string() + "'";
    const int status = std::system(command.c_str());
    errors_ = tests::read_text(dir_ / "stderr");
    return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  }

  void expect_png(const std::string& name) {
    const auto file = out_dir() / name;
    ASSERT_TRUE(std::filesystem::exists(file)) << file;
    EXPECT_GT(std::filesystem::file_size(file), 1000U) << file;
    EXPECT_EQ(tests::read_text(file).substr(0, 8), "\x89PNG\r\n\x1a\n") << file;
  }

  std::filesystem::path csv_dir() const { return dir_ / "csv"; }
  std::filesystem::path out_dir() const { return dir_ / "plots"; }
  std::string errors_;
};

const std::vector<std::string> all_streams = {"plant.state", "mainframe.command", "plant.counters",
                                              "plant.dacs"};

TEST_F(PlotRun, FullRunGivesBothPlots) {
  make_run(all_streams);
  EXPECT_EQ(plot(), 0) << errors_;
  expect_png("path.png");
  expect_png("history.png");
  EXPECT_EQ(errors_, "");
}

TEST_F(PlotRun, MissingStreamsAreLeftOutWithAWarning) {
  make_run({"plant.state"});
  EXPECT_EQ(plot(), 0) << errors_;
  expect_png("path.png");
  expect_png("history.png");
  for (const char* missing :
       {"mainframe.command.csv: missing", "plant.counters.csv: missing", "plant.dacs.csv: missing"})
    EXPECT_NE(errors_.find(missing), std::string::npos) << errors_;
  EXPECT_EQ(errors_.find("Traceback"), std::string::npos) << errors_;
}

TEST_F(PlotRun, NoStreamsAtAllStillSucceeds) {
  std::filesystem::create_directories(csv_dir());
  EXPECT_EQ(plot(), 0) << errors_;
  expect_png("path.png");  // the floor alone
  EXPECT_FALSE(std::filesystem::exists(out_dir() / "history.png"));
  EXPECT_NE(errors_.find("history.png is not written"), std::string::npos) << errors_;
}

TEST_F(PlotRun, MissingColumnIsLeftOut) {
  std::filesystem::create_directories(csv_dir());
  write("csv/plant.state.csv", "t [s],x [m],y [m]\n0.000000000,1,2\n0.100000000,1.5,2\n");
  EXPECT_EQ(plot(), 0) << errors_;
  expect_png("history.png");
  EXPECT_NE(errors_.find("stream plant.state has no column yaw"), std::string::npos) << errors_;
}

TEST_F(PlotRun, StreamsWithoutSamplesDoNotCrash) {
  std::filesystem::create_directories(csv_dir());
  write("csv/plant.state.csv", "t [s],x [m],y [m],yaw [rad]\n");
  write("csv/mainframe.command.csv", "t [s],yaw [rad],x [m],y [m],mode\n");
  write("csv/plant.counters.csv", "t [s],ch1 [count],ch2 [count]\n");
  write("csv/plant.dacs.csv", "t [s],z [count],pitch [count],roll [count]\n");
  EXPECT_EQ(plot(), 0) << errors_;
  expect_png("path.png");
  expect_png("history.png");
}

TEST_F(PlotRun, MalformedCsvIsNamedAndFailsTheRun) {
  make_run(all_streams);
  write("csv/plant.dacs.csv", "t [s],z [count],pitch [count],roll [count]\n0.0,1,2,3\n0.1,1,two,3\n");
  EXPECT_EQ(plot(), 1) << errors_;
  EXPECT_NE(errors_.find("plant.dacs.csv: line 3: column 'pitch' is 'two', expected a number"),
            std::string::npos)
      << errors_;
  EXPECT_EQ(errors_.find("Traceback"), std::string::npos) << errors_;
  expect_png("path.png");
  expect_png("history.png");
}

TEST_F(PlotRun, BadCommandLineIsRefused) {
  EXPECT_EQ(plot(), 2);
  EXPECT_NE(errors_.find("not a directory"), std::string::npos) << errors_;
}

}  // namespace
}  // namespace flatfloor::log
