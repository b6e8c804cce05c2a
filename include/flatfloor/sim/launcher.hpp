#pragma once
// `flatfloor run SCENARIO` (docs/scenarios.md): wires the closed loop's processes together (pty
// pairs for the serial link, pipe pairs for lockstep, a CAN bus), starts them, watches them, stops
// them cleanly on success, failure or Ctrl-C, and summarises the run from its logs.

#include <signal.h>
#include <sys/types.h>

#include <chrono>
#include <filesystem>
#include <map>
#include <optional>
#include <ostream>
#include <string>
#include <utility>
#include <vector>

#include "flatfloor/sim/scenario.hpp"
#include "flatfloor/sim/summary.hpp"

namespace flatfloor::sim {

// One process of the run.
struct ProcessSpec {
  std::string name;               // "mainframe", "emu", "onboard", "plant": RUN/<name>.stderr
  std::filesystem::path program;
  std::vector<std::string> args;  // after argv[0]
  std::vector<int> keep_fds;      // what it inherits besides stdin/out/err; the rest closes on exec
};

// What the launcher created for a run, as the processes' command lines name it.
struct Wiring {
  struct Pty {
    int master = -1;      // handed over as "fd:N"
    std::string slave;    // opened by path: /dev/pts/N
  };
  // One pipe pair per lockstep follower: ticks from the plant, dones back.
  struct Pipes {
    int tick_read = -1;   // the follower's
    int tick_write = -1;  // the plant's
    int done_read = -1;   // the plant's
    int done_write = -1;  // the follower's
  };
  Pty ground;                   // the mainframe's end (the emulator's ground side when emulated)
  std::optional<Pty> vehicle;   // with an emulator: its vehicle side, TOM-B's end
  std::map<std::string, Pipes> lockstep;  // by follower name; empty in real time
  std::string bus;              // "udp:GROUP:PORT" or a CAN interface
};

// The followers in the plant's tick order (docs/simulation.md): data flows mainframe -> link
// emulator -> executive within a major cycle.
std::vector<std::string> followers(const Scenario& scenario);

// The processes' command lines, in the order they are started: the plant (the device nodes and
// the clock) first, then the mainframe, the emulator, the onboard.
std::vector<ProcessSpec> plan(const Scenario& scenario, const Wiring& wiring,
                              const std::filesystem::path& run_dir,
                              const std::filesystem::path& bin_dir);

// flatfloor-link-emu's config for the scenario's [link] (RUN/link-emu.toml).
std::string emulator_config(const Scenario& scenario);

// Children started and watched together. Stdout and stderr of each go to DIR/<name>.stdout and
// DIR/<name>.stderr; stdin is /dev/null. Each runs in its own process group (a Ctrl-C at the
// terminal reaches the launcher alone, which stops them in order) and gets SIGTERM should the
// launcher die. Construction blocks SIGCHLD, SIGINT and SIGTERM for this process and watches
// them through a signalfd; destruction kills what still runs and restores the signal mask.
class ProcessGroup {
 public:
  explicit ProcessGroup(std::filesystem::path dir);
  ~ProcessGroup();
  ProcessGroup(const ProcessGroup&) = delete;
  ProcessGroup& operator=(const ProcessGroup&) = delete;

  // Throws std::runtime_error naming the program when it cannot be started (exec failed).
  void start(const ProcessSpec& spec);

  struct Event {
    enum class Kind { exited, signal, timeout } kind = Kind::timeout;
    std::string name;  // exited: who
    int status = 0;    // exited: the exit code, or 128 + the signal that killed it
    double cpu_seconds = 0.0;  // exited: its user + system CPU time
    int signal = 0;    // signal: SIGINT or SIGTERM to the launcher
  };
  // The next child exit (reaped) or stop signal, or a timeout.
  Event wait(std::chrono::milliseconds timeout);

  // SIGTERM to every running child, SIGKILL to those still running after `grace`; reaps all.
  // Returns the exits it reaped.
  std::vector<Event> stop_all(std::chrono::milliseconds grace);
  // Every child's CPU time (user + system), by name, as each was reaped.
  const std::map<std::string, double>& cpu_seconds() const { return cpu_seconds_; }

  bool running(const std::string& name) const;
  std::size_t running_count() const;
  // The children that are stopped now (SIGSTOP, a debugger): they answer nobody.
  std::vector<std::string> stopped() const;
  std::filesystem::path stderr_path(const std::string& name) const;

 private:
  struct Child {
    std::string name;
    pid_t pid = -1;
  };
  std::optional<Event> reap_one();

  std::filesystem::path dir_;
  std::vector<Child> children_;
  std::map<std::string, double> cpu_seconds_;
  int signal_fd_ = -1;
  sigset_t old_mask_{};
};

// A descriptor held for a run's life: what it claims (the run folder's lock, the bus's port) is
// released when it closes. Closed on exec: no child holds it.
class Held {
 public:
  Held() = default;
  explicit Held(int fd) : fd_(fd) {}
  Held(Held&& other) noexcept : fd_(std::exchange(other.fd_, -1)) {}
  Held& operator=(Held&& other) noexcept;
  Held(const Held&) = delete;
  Held& operator=(const Held&) = delete;
  ~Held();
  int fd() const { return fd_; }

 private:
  int fd_ = -1;
};

struct LaunchOptions {
  std::filesystem::path run_dir;      // empty: out/<scenario name>
  std::string bus;                    // empty: the scenario's
  std::filesystem::path bin_dir;      // the flatfloor-* programs
  std::filesystem::path plot_tool;    // tools/plot_run.py; empty: no plots
  bool plots = true;
  std::chrono::milliseconds stop_grace{5000};  // SIGTERM to SIGKILL, and for followers to finish
  // The caller's claim_run_dir(run_dir), held while it wrote files the run reads; none: the run
  // claims the folder itself.
  const Held* run_dir_claim = nullptr;
};

struct RunReport {
  Summary summary;
  std::filesystem::path run_dir;
  std::vector<std::string> warnings;  // plots or CSV that could not be made
};

// Runs the scenario to its end and summarises it. Progress and warnings go to `progress`. Throws
// std::runtime_error when the run cannot be set up at all (a run folder that is not one, a pty
// or pipe that cannot be made); a process that fails to start or exits unexpectedly is an outcome
// (failed), not an exception.
RunReport run_scenario(const Scenario& scenario, const LaunchOptions& options,
                       std::ostream& progress);

// `flatfloor ace PLAN --link DEVICE` (docs/calibration.md, "On the vehicle"): the mainframe
// alone, on the link to a TOM-B that runs by itself (the vehicle on hardware, or any
// flatfloor-onboard started elsewhere), flying a command sequence in real time until its Stop.
struct LinkRun {
  std::filesystem::path commands;     // flatfloor-mainframe run --commands
  std::string device;                 // the link's serial device: a path or fd:N (inherited)
  std::filesystem::path link_config;  // empty: the built-in defaults
  double duration = 0.0;              // s: the Stop goes out at the first cycle at or after it
  std::filesystem::path run_dir;      // emptied first, as for a scenario: mainframe.fflog, ...
  std::filesystem::path bin_dir;      // flatfloor-mainframe
  std::chrono::milliseconds stop_grace{5000};  // after a Ctrl-C: SIGTERM (its Stop) to SIGKILL
  const Held* run_dir_claim = nullptr;         // as LaunchOptions's
};

struct LinkRunReport {
  Outcome outcome = Outcome::failed;  // complete, abort (TOM-B said FLAG -1), failed, interrupted
  std::string failure;                // failed: the mainframe's exit and last words
  double wall_seconds = 0.0;
};

// Throws std::runtime_error when the run folder cannot be prepared or the program is missing.
LinkRunReport run_on_link(const LinkRun& run, std::ostream& progress);

// The run folder's lock file: an exclusive flock on it, held while a run uses the folder.
inline constexpr const char* run_lock_file = "run.lock";

// Claims `dir` for one run: created if missing, then locked; a folder another run holds is a
// std::runtime_error naming it, before anything is touched. The claim lasts while the Held lives.
[[nodiscard]] Held claim_run_dir(const std::filesystem::path& dir);
// Empties a folder this process has claimed, saying so on `progress`, if it holds only what a run
// writes (.fflog, .stderr, .stdout, .json, .toml, launch.txt, run.lock, csv/, plots/). Anything
// else in it is a std::runtime_error: the launcher never deletes what it did not write.
void clear_run_dir(const std::filesystem::path& dir, std::ostream& progress);
// Both: an empty run folder, claimed while the result lives.
[[nodiscard]] Held prepare_run_dir(const std::filesystem::path& dir, std::ostream& progress);

// --onboard-program's words (split at spaces; no quoting), the first made a path to an
// executable through PATH when it names none. std::invalid_argument saying what is wrong.
std::vector<std::string> program_words(const std::string& command);

// The bus for one run: the scenario's (or the override's) interface, or for "udp" a loopback
// multicast group on a UDP port the kernel has just handed out. `hold` keeps 127.0.0.1 bound on
// that port while the run lives, so no other run is handed it (docs/udp-bus.md).
struct ChosenBus {
  std::string spec;
  Held hold;  // none for an interface or an explicit udp:GROUP:PORT
};
[[nodiscard]] ChosenBus choose_bus(const std::string& requested);

}  // namespace flatfloor::sim
