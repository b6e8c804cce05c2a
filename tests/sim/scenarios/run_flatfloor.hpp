#pragma once
// Runs build/bin/flatfloor as a person would and hands back its exit status (and, for `run` on a
// shipped scenario, its summary JSON). Waits with a blocking waitpid: the launcher itself bounds
// every process it starts.

#include <gtest/gtest.h>

#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>

#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

extern char** environ;

namespace flatfloor::sim::testing {

inline const std::string launcher = FLATFLOOR_BINARY_DIR "/bin/flatfloor";

// Runs `args` (args[0] the program) to its end with stdout and stderr into `output`; its exit
// code, -1 if it did not exit normally.
inline int run_program(std::vector<std::string> args, const std::filesystem::path& output) {
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, 1, output.c_str(), O_WRONLY | O_CREAT | O_TRUNC,
                                   0644);
  posix_spawn_file_actions_adddup2(&actions, 1, 2);
  pid_t pid = -1;
  const int spawned = posix_spawn(&pid, argv[0], &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  if (spawned != 0) {
    ADD_FAILURE() << "cannot start " << args[0];
    return -1;
  }
  int status = 0;
  waitpid(pid, &status, 0);
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

struct LauncherRun {
  int status = -1;
  nlohmann::json summary;
  std::filesystem::path out;  // the run folder
};

inline LauncherRun run_flatfloor(const std::string& scenario, const std::filesystem::path& dir,
                                 std::vector<std::string> extra = {}) {
  std::filesystem::create_directories(dir);
  LauncherRun run;
  run.out = dir / "run";
  const auto json = dir / "summary.json";
  std::vector<std::string> args = {launcher, "run",
                                   FLATFLOOR_SOURCE_DIR "/config/scenarios/" + scenario + ".toml",
                                   "--out", run.out.string(), "--summary-json", json.string(),
                                   "--no-plots"};
  args.insert(args.end(), extra.begin(), extra.end());
  run.status = run_program(args, dir / "launcher.txt");
  std::ifstream in(json);
  if (!in) {
    ADD_FAILURE() << "no summary JSON; the launcher said:\n" << std::ifstream(dir / "launcher.txt").rdbuf();
    return run;
  }
  run.summary = nlohmann::json::parse(in);
  return run;
}

// Every criterion passed; otherwise the failing ones and the launcher's own words.
inline void expect_all_passed(const LauncherRun& run, const std::filesystem::path& dir) {
  EXPECT_EQ(run.status, 0) << std::ifstream(dir / "launcher.txt").rdbuf();
  for (const auto& c : run.summary["criteria"])
    EXPECT_TRUE(c["passed"].get<bool>())
        << c["name"] << ": expected " << c["expected"] << ", measured " << c["measured"];
}

}  // namespace flatfloor::sim::testing
