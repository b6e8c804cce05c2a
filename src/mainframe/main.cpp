// flatfloor-mainframe: the mainframe's batch interface and its process on the link (README,
// docs/omm-svx.md).
//   simulate [--dat DIR | --config FILE] --hand FILE --csv OUT [--integrator report|exact]
//            [--orbit-rate W]
//   svx [--dat DIR | --config FILE] --mode 0|1 --in STATES --out CMDS
//   run [--dat DIR | --config FILE] (--hand FILE | --commands FILE) --device DEV
//       [--link-config FILE] [--duration S] [--log FILE] [--integrator report|exact]
//       [--lockstep NAME:IN_FD:OUT_FD --lockstep-input KEY]

#include "flatfloor/link/config.hpp"
#include "flatfloor/log/output.hpp"
#include "flatfloor/mainframe/batch.hpp"
#include "flatfloor/mainframe/command_sequence.hpp"
#include "flatfloor/mainframe/link_run.hpp"
#include "flatfloor/mainframe/svx.hpp"
#include "flatfloor/mainframe/svx_csv.hpp"
#include "flatfloor/sim/lockstep.hpp"

#include <CLI/CLI.hpp>

#include "flatfloor/cli.hpp"
#include <fmt/format.h>

#include <atomic>
#include <charconv>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <optional>
#include <string>

namespace mf = flatfloor::mainframe;

namespace {

struct ConfigSource {
  std::string dat_dir;
  std::string config_file;

  CLI::Option* dat = nullptr;
  CLI::Option* config = nullptr;

  void add_to(CLI::App& cmd) {
    dat = cmd.add_option("--dat", dat_dir,
                         "folder with INITCON.DAT, MDLPRM.DAT, SVXINT.DAT (report layouts)");
    config = cmd.add_option("--config", config_file, "the project's TOML config file");
    dat->excludes(config);
  }

  // Given but empty is an error, not the defaults: `--dat "$DIR"` with DIR unset must not run.
  mf::MainframeConfig load() const {
    if (dat->count() > 0) return mf::load_dat_dir(dat_dir);
    if (config->count() > 0) return mf::load_config(config_file);
    return {};
  }

  std::string name() const {
    if (dat->count() > 0) return dat_dir;
    if (config->count() > 0) return config_file;
    return "the built-in mainframe defaults";
  }
};

// Strictly a decimal number: CLI11 would take "0x10" as 16 and let "1e-400" underflow to 0.
double parse_decimal(const std::string& text, const char* option, const char* expected) {
  double value = 0.0;
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), value);
  if (ec != std::errc() || end != text.data() + text.size())
    throw mf::ConfigError(
        fmt::format("{}: expected {} as a decimal number, got \"{}\"", option, expected, text));
  return value;
}

std::chrono::nanoseconds parse_duration(const std::string& text) {
  const double s = parse_decimal(text, "--duration", "a time in s");
  if (!(s > 0.0 && s <= mf::max_sequence_time))
    throw mf::ConfigError(fmt::format("--duration: {} s is outside (0, {:g}] s", text,
                                      mf::max_sequence_time));
  return std::chrono::nanoseconds(std::llround(s * 1e9));
}

std::atomic<bool> terminate_requested{false};
extern "C" void on_terminate(int) {
  terminate_requested = true;
  flatfloor::sim::request_stop();  // in lockstep a stopped plant never ticks again
}

// No SA_RESTART: the signal should end a wait, and every wait in the run loop retries on EINTR.
void stop_on_signals() {
  struct sigaction action {};
  action.sa_handler = on_terminate;
  sigemptyset(&action.sa_mask);
  sigaction(SIGINT, &action, nullptr);
  sigaction(SIGTERM, &action, nullptr);
}

struct RunArguments {
  ConfigSource source;
  std::string hand, commands, device, link_config, duration, log, integrator, lockstep, input;
  CLI::Option* hand_option = nullptr;
  CLI::Option* commands_option = nullptr;
  CLI::Option* duration_option = nullptr;
  CLI::Option* lockstep_option = nullptr;

  void add_to(CLI::App& cmd) {
    source.add_to(cmd);
    hand_option = cmd.add_option("--hand", hand, "hand-controller script (HNDSGL.DAT) flown "
                                                 "through OMM and SVX, one word per cycle");
    commands_option = cmd.add_option("--commands", commands,
                                     "command sequence (CSV: t,yaw,x,y,z,pitch,roll,mode), the "
                                     "row in force at each cycle's time");
    hand_option->excludes(commands_option);
    cmd.add_option("--device", device, "serial device of the link: a path or fd:N")->required();
    cmd.add_option("--link-config", link_config, "link configuration (config/link.toml); "
                                                 "defaults built in");
    duration_option = cmd.add_option("--duration", duration, "s: Stop at the first cycle at or "
                                                             "after it");
    cmd.add_option("--log", log, "run log to create (docs/log.md)");
    auto* integrator_option =
        cmd.add_option("--integrator", integrator, "report | exact (default: from the config)");
    lockstep_option = cmd.add_option("--lockstep", lockstep, "NAME:IN_FD:OUT_FD: follow the "
                                                             "plant's ticks (docs/simulation.md)");
    auto* input_option = cmd.add_option("--lockstep-input", input,
                                        "the lockstep total of the telemetry bytes, e.g. "
                                        "onboard.link_tx");
    lockstep_option->needs(input_option);
    input_option->needs(lockstep_option);
    // OMM's inputs mean nothing to a command sequence: refuse them rather than ignore them.
    commands_option->excludes(source.dat)->excludes(source.config)->excludes(integrator_option);
  }

  int execute() const {
    if (hand_option->count() == 0 && commands_option->count() == 0)
      throw mf::ConfigError("run: expected --hand FILE or --commands FILE (what to fly)");
    auto link = link_config.empty() ? flatfloor::link::LinkConfig{}
                                    : flatfloor::link::load_link_config(link_config);
    const std::string link_source =
        link_config.empty() ? "the built-in link defaults" : link_config;
    link.serial.device = device;

    mf::RunOptions options;
    if (duration_option->count() > 0) options.duration = parse_duration(duration);
    if (lockstep_option->count() > 0) {
      options.lockstep = flatfloor::sim::parse_endpoint(lockstep, "--lockstep");
      options.lockstep_input = input;
    }
    options.log_file = log;
    options.terminate = &terminate_requested;

    auto flight = [&] {
      if (commands_option->count() > 0)
        return mf::Flight::sequence(mf::read_command_sequence(commands), link, link_source);
      auto config = source.load();
      if (!integrator.empty())
        config.integrator = mf::integrator_from_name(integrator, "--integrator");
      mf::validate(config, "command line");
      return mf::Flight::hand(config, source.name(), mf::read_hand_file(hand), hand, link,
                              link_source);
    }();
    options.link = link;

    stop_on_signals();
    const auto report = mf::run_on_link(flight, options);
    fmt::print("{}", mf::summary(report));
    const int status = mf::exit_status(report.result);
    if (status != 0) fmt::print(stderr, "flatfloor-mainframe: {}\n", report.message);
    return status;
  }
};

// On stdout, or on stderr when the CSV itself goes to stdout ("-").
void print_summary(const mf::MainframeConfig& config, const std::vector<mf::SimulationRow>& rows,
                   const std::string& csv) {
  std::FILE* out = csv == "-" ? stderr : stdout;
  const auto& last = rows.back();
  const auto& p = last.state.position;
  const auto& q = last.state.quaternion;
  const double rotation = 2.0 * std::acos(std::min(1.0, std::abs(q[3])));
  fmt::print(out, "flatfloor-mainframe simulate: {} major cycles ({:.1f} s), integrator {}, N = {}, "
             "orbit rate {:.9f} rad/s\n",
             rows.size() - 1, last.t,
             config.integrator == mf::Integrator::report ? "report" : "exact",
             config.model.minor_steps, mf::orbit_rate(config));
  fmt::print(out, "  final position (LVF) x {:.6f} y {:.6f} z {:.6f} m, attitude {:.6f} rad from start\n",
             p.x(), p.y(), p.z(), rotation);
  fmt::print(out, "  final command: yaw {:.4f} rad, X {:.4f} m, Y {:.4f} m, Z {:.4f} m, pitch {:.4f} "
             "rad, roll {:.4f} rad, mode {}\n",
             last.command.yaw, last.command.x, last.command.y, last.command.z,
             last.command.pitch, last.command.roll, static_cast<int>(last.command.mode));
  fmt::print(out, "  wrote {} rows to {}\n", rows.size(), csv);
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"flatfloor mainframe: OMM (OMV model) and SVX (state vector -> command string)"};
  app.require_subcommand(1);

  ConfigSource sim_source;
  std::string hand_file, csv_file, integrator, orbit_rate;
  auto* simulate = app.add_subcommand("simulate", "run OMM and SVX over a hand-controller file");
  sim_source.add_to(*simulate);
  simulate->add_option("--hand", hand_file, "HNDSGL.DAT: one 12-digit hand word per major cycle")
      ->required();
  simulate->add_option("--csv", csv_file, "output CSV, one row per major cycle")->required();
  simulate->add_option("--integrator", integrator, "report | exact (default: from the config)");
  auto* orbit_rate_option = simulate->add_option(
      "--orbit-rate", orbit_rate, "orbit rate in rad/s, replacing the one computed from the altitude");

  ConfigSource svx_source;
  int mode = 1;
  std::string states_file, commands_file;
  auto* svx = app.add_subcommand("svx", "SVX alone: state vectors in, commands out");
  svx_source.add_to(*svx);
  svx->add_option("--mode", mode, "1 position control, 0 rate control (others: position)")
      ->required();
  svx->add_option("--in", states_file, "CSV of state vectors, header s1,...,s14")->required();
  svx->add_option("--out", commands_file, "output CSV of commands")->required();

  RunArguments run_arguments;
  auto* run = app.add_subcommand(
      "run", "the mainframe on the link: hello, one command per major cycle, telemetry in, Stop");
  run_arguments.add_to(*run);

  if (const auto status = flatfloor::parse_command_line(app, argc, argv)) return *status;

  int status = 0;
  try {
    if (run->parsed()) {
      status = run_arguments.execute();
    } else if (simulate->parsed()) {
      auto config = sim_source.load();
      if (!integrator.empty()) config.integrator = mf::integrator_from_name(integrator, "--integrator");
      if (orbit_rate_option->count() > 0)
        config.orbit_rate = parse_decimal(orbit_rate, "--orbit-rate", "a rate in rad/s");
      mf::validate(config, "command line");
      const auto hand = mf::read_hand_file(hand_file);
      const auto rows = mf::simulate(config, hand);
      mf::write_simulation_csv(csv_file, rows);
      print_summary(config, rows, csv_file);
    } else {
      const auto config = svx_source.load();
      const auto states = mf::read_state_csv(states_file);
      mf::Svx transform(config.svx);
      std::vector<flatfloor::Command> commands;
      commands.reserve(states.size());
      for (const auto& s : states) commands.push_back(transform(s, mode));
      mf::write_command_csv(commands_file, commands);
      fmt::print(commands_file == "-" ? stderr : stdout,
                 "flatfloor-mainframe svx: {} state vectors -> {}\n", states.size(), commands_file);
    }
  } catch (const std::exception& e) {
    fmt::print(stderr, "flatfloor-mainframe: {}\n", e.what());
    status = 1;
  }
  return flatfloor::log::finish_stdout(status, "flatfloor-mainframe");
}
