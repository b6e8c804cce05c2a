// flatfloor: the closed loop's launcher (docs/scenarios.md).
//   run SCENARIO [--summary-json FILE] [--out DIR] [--bus SPEC] [--sensors FRAGMENT] [--no-plots]
//       [--onboard-program COMMAND]
//   ace PLAN [--scenario BASE] [--out DIR] [--bus SPEC] [--reposition S] [--no-plots]
//   ace PLAN --link DEVICE [--link-config FILE] [--vehicle FILE] [--out DIR] [--reposition S]
//   log csv LOG DIR

#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include <filesystem>
#include <iostream>
#include <optional>

#include "flatfloor/cli.hpp"
#include "flatfloor/config/error.hpp"
#include "flatfloor/log/log.hpp"
#include "flatfloor/log/output.hpp"
#include "flatfloor/calib/ace_plan.hpp"
#include "flatfloor/onboard/vehicle_config.hpp"
#include "flatfloor/sim/ace.hpp"
#include "flatfloor/sim/launcher.hpp"
#include "flatfloor/sim/scenario.hpp"

namespace fs = std::filesystem;
namespace sim = flatfloor::sim;

namespace {

constexpr int exit_failed = 1;
constexpr int exit_bad_input = 2;
constexpr int exit_interrupted = 130;  // 128 + SIGINT, as a shell reports it

// Runs `scenario` with the programs beside this one; nullopt (the error said, as bad input) when
// the bus spec is wrong or the run cannot be set up.
std::optional<sim::RunReport> launch(const char* command, const sim::Scenario& scenario,
                                     const std::string& out, const std::string& bus, bool plots,
                                     const sim::Held* run_dir_claim = nullptr) {
  if (!bus.empty() && !sim::valid_bus(bus)) {
    std::cerr << command << ": --bus " << bus
              << ": expected udp, udp:GROUP:PORT or a CAN interface name such as vcan0\n";
    return std::nullopt;
  }
  sim::LaunchOptions options;
  options.run_dir = out;
  options.bus = bus;
  // build/bin/flatfloor finds build/bin/flatfloor-plant and the others beside itself.
  options.bin_dir = fs::read_symlink("/proc/self/exe").parent_path();
  options.plot_tool = FLATFLOOR_PLOT_TOOL;
  options.plots = plots;
  options.run_dir_claim = run_dir_claim;
  try {
    return sim::run_scenario(scenario, options, std::cerr);
  } catch (const std::exception& e) {
    std::cerr << command << ": " << e.what() << '\n';
    return std::nullopt;
  }
}

int run(const std::string& scenario_file, const std::string& summary_json, const std::string& out,
        const std::string& bus, const std::string& sensors, const std::string& onboard_program,
        bool plots) {
  sim::Scenario scenario;
  try {
    scenario = sim::load_scenario(scenario_file);
    if (!sensors.empty()) {
      if (!fs::is_regular_file(sensors))
        throw flatfloor::config::ConfigError("--sensors " + sensors + ": no such file");
      scenario.onboard.sensors = sensors;
    }
    if (!onboard_program.empty()) scenario.onboard.program = sim::program_words(onboard_program);
  } catch (const std::exception& e) {
    std::cerr << "flatfloor run: " << e.what() << '\n';
    return exit_bad_input;
  }
  const auto launched = launch("flatfloor run", scenario, out, bus, plots);
  if (!launched) return exit_bad_input;
  const sim::RunReport& report = *launched;
  std::cout << sim::format_summary(report.summary);
  for (const auto& w : report.warnings) std::cerr << "flatfloor run: warning: " << w << '\n';
  if (!summary_json.empty()) {
    try {
      flatfloor::log::write_output(
          summary_json, [&](std::ostream& json) { json << sim::summary_json(report.summary); });
    } catch (const std::runtime_error& e) {
      std::cerr << "flatfloor run: cannot write the summary: " << e.what() << '\n';
      return exit_failed;
    }
  }
  std::cout << fmt::format("run folder: {} (logs, csv/, plots/)\n", report.run_dir.string());
  if (report.summary.outcome == sim::Outcome::interrupted) return exit_interrupted;
  return report.summary.passed() ? 0 : exit_failed;
}

// The ACE schedule's commands, beside the run folder (which a launch empties first):
// DIR.commands.csv, written while the folder is claimed so that a second run on it cannot replace
// them under the first. Returns the file.
fs::path write_schedule(const fs::path& run_dir, const sim::AceSchedule& schedule) {
  // "out/ace/" names the folder out/ace, not a file in it.
  const fs::path dir = run_dir.has_filename() ? run_dir : run_dir.parent_path();
  fs::create_directories(dir.parent_path().empty() ? fs::path(".") : dir.parent_path());
  const fs::path commands = dir.string() + ".commands.csv";
  flatfloor::log::write_output(commands, [&](std::ostream& out) { out << schedule.commands_csv; });
  return commands;
}

// flatfloor ace PLAN: the plan as a scenario on the base's closed loop, then the ACE log.
int ace(const std::string& plan_file, const std::string& base, const std::string& out,
        const std::string& bus, double reposition, bool plots) {
  sim::Scenario scenario;
  sim::AceSchedule schedule;
  sim::Held claim;
  fs::path commands;
  try {
    scenario = sim::load_scenario(base);
    const auto plan = flatfloor::calib::load_ace_plan(plan_file);
    const auto vehicle = flatfloor::onboard::load_vehicle_config(scenario.onboard.vehicle.string());
    schedule = sim::ace_schedule(plan, vehicle, reposition);
    const fs::path run_dir = out.empty() ? fs::path("out") / scenario.name : fs::path(out);
    claim = sim::claim_run_dir(run_dir);
    commands = write_schedule(run_dir, schedule);
    scenario.mainframe.commands = commands;
    scenario.duration = schedule.duration;
  } catch (const std::exception& e) {
    std::cerr << "flatfloor ace: " << e.what() << '\n';
    return exit_bad_input;
  }
  const auto launched = launch("flatfloor ace", scenario, out, bus, plots, &claim);
  if (!launched) return exit_bad_input;
  const sim::RunReport& report = *launched;
  std::cout << sim::format_summary(report.summary);
  if (report.summary.outcome == sim::Outcome::interrupted) return exit_interrupted;
  if (!report.summary.passed()) return exit_failed;
  const fs::path ace_log = report.run_dir / "ace.fflog";
  try {
    const auto torn = sim::write_ace_log(report.run_dir / "plant.fflog", schedule, ace_log);
    if (!torn.empty()) std::cerr << "flatfloor ace: warning: the plant log: " << torn << '\n';
  } catch (const std::exception& e) {
    std::cerr << "flatfloor ace: " << e.what() << '\n';
    return exit_failed;
  }
  std::cout << fmt::format("ACE log: {} ({} runs, commands in {}); fit it with\n  flatfloor-calib {} "
                           "-o {}\n",
                           ace_log.string(), schedule.markers.size() / 2, commands.string(),
                           ace_log.string(), (report.run_dir / "calibration.json").string());
  return 0;
}

// flatfloor ace PLAN --link DEVICE: the plan's commands to a TOM-B that runs by itself; its own
// log (flatfloor-onboard --log) holds the data.
int ace_on_link(const std::string& plan_file, const std::string& vehicle_file,
                const std::string& device, const std::string& link_config, const std::string& out,
                double reposition) {
  sim::LinkRun run;
  sim::AceSchedule schedule;
  sim::Held claim;
  try {
    const auto plan = flatfloor::calib::load_ace_plan(plan_file);
    const auto vehicle = flatfloor::onboard::load_vehicle_config(vehicle_file);
    schedule = sim::ace_schedule(plan, vehicle, reposition);
    run.run_dir = out.empty() ? fs::path("out") / "ace-vehicle" : fs::path(out);
    claim = sim::claim_run_dir(run.run_dir);
    run.run_dir_claim = &claim;
    run.commands = write_schedule(run.run_dir, schedule);
  } catch (const std::exception& e) {
    std::cerr << "flatfloor ace: " << e.what() << '\n';
    return exit_bad_input;
  }
  run.device = device;
  run.link_config = link_config;
  run.duration = schedule.duration;
  run.bin_dir = fs::read_symlink("/proc/self/exe").parent_path();
  sim::LinkRunReport report;
  try {
    report = sim::run_on_link(run, std::cerr);
  } catch (const std::exception& e) {
    std::cerr << "flatfloor ace: " << e.what() << '\n';
    return exit_bad_input;
  }
  if (report.outcome == sim::Outcome::interrupted) return exit_interrupted;
  if (report.outcome != sim::Outcome::complete) {
    std::cerr << fmt::format("flatfloor ace: {}: {}\n", sim::to_string(report.outcome), report.failure);
    return exit_failed;
  }
  std::cout << fmt::format(
      "flew {} ACE runs on {} in {:.0f} s (commands in {}, the mainframe's log in {}).\n"
      "The data is in TOM-B's own log (flatfloor-onboard --log on the vehicle); fit it with\n"
      "  flatfloor-calib ONBOARD_LOG --vehicle {} -o calibration.json\n",
      schedule.markers.size() / 2, device, report.wall_seconds, run.commands.string(),
      (run.run_dir / "mainframe.fflog").string(), vehicle_file);
  return 0;
}

int log_csv(const std::string& log, const std::string& dir) {
  try {
    std::error_code ec;
    fs::create_directories(dir, ec);
    std::string warning;
    bool damaged = false;
    for (const auto& file : flatfloor::log::write_csvs(log, dir, warning, &damaged))
      std::cout << file << '\n';
    // A torn last record is what a crash leaves (docs/log.md); damage before it lost records.
    if (damaged) {
      std::cerr << "flatfloor log csv: " << warning << "; the CSVs hold the records before it\n";
      return exit_failed;
    }
    if (!warning.empty()) std::cerr << "flatfloor log csv: warning: " << log << ": " << warning << '\n';
    return 0;
  } catch (const std::exception& e) {
    std::cerr << "flatfloor log csv: " << e.what() << '\n';
    return exit_failed;
  }
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"flatfloor: run a closed-loop scenario; convert run logs"};
  app.require_subcommand(1);
  // An empty --out or --bus is a mistake (an unset shell variable), not a wish for the default.
  const CLI::Validator non_empty(
      [](const std::string& value) { return value.empty() ? std::string("expected a value, not an empty string") : std::string(); },
      "NON-EMPTY");

  std::string scenario, summary_json, out, bus;
  bool no_plots = false;
  auto* run_cmd = app.add_subcommand("run", "run a scenario (config/scenarios/*.toml)");
  run_cmd->add_option("SCENARIO", scenario, "the scenario file")->required();
  run_cmd->add_option("--summary-json", summary_json, "also write the summary's figures as JSON");
  run_cmd->add_option("--out", out, "the run folder (default: out/<scenario name>)")->check(non_empty);
  run_cmd->add_option("--bus", bus, "the CAN bus instead of the scenario's: udp, udp:GROUP:PORT "
                                    "or an interface such as vcan0")->check(non_empty);
  run_cmd->add_flag("--no-plots", no_plots, "skip tools/plot_run.py");
  std::string sensors;
  run_cmd->add_option("--sensors", sensors, "flatfloor-calib's --fragment for the executive's "
                                            "sensors instead of the scenario's [onboard] sensors");
  std::string onboard_program;
  run_cmd->add_option("--onboard-program", onboard_program,
                      "the command that runs flatfloor-onboard instead of the one beside this "
                      "program, its words split at spaces, e.g. \"qemu-aarch64 -L "
                      "/usr/aarch64-linux-gnu build-aarch64/bin/flatfloor-onboard\"");

  std::string plan, base = "config/ace/base.toml";
  double reposition = 40.0;
  auto* ace_cmd = app.add_subcommand("ace", "fly an ACE calibration plan through the executive "
                                            "(docs/calibration.md)");
  ace_cmd->add_option("PLAN", plan, "the ACE plan (config/ace/plan.toml)")->required();
  ace_cmd->add_option("--scenario", base, "the closed loop to fly it in (default "
                                          "config/ace/base.toml)");
  ace_cmd->add_option("--out", out, "the run folder (default: out/<the scenario's name>)")
      ->check(non_empty);
  ace_cmd->add_option("--bus", bus, "the CAN bus instead of the scenario's")->check(non_empty);
  ace_cmd->add_option("--reposition", reposition, "s to bring the base to each run's heading and "
                                                  "to rest (default 40)");
  ace_cmd->add_flag("--no-plots", no_plots, "skip tools/plot_run.py");
  std::string link_device, link_config, vehicle = "config/vehicle.toml";
  auto* link_option = ace_cmd->add_option(
      "--link", link_device, "fly it on the vehicle: only the mainframe runs, on this serial "
                             "device to TOM-B (a path or fd:N); the data is TOM-B's own log");
  ace_cmd->add_option("--link-config", link_config, "with --link: the link configuration "
                                                    "(config/link.toml); defaults built in")
      ->needs(link_option);
  ace_cmd->add_option("--vehicle", vehicle, "with --link: the vehicle config TOM-B flies with "
                                            "(default config/vehicle.toml)")
      ->needs(link_option);
  for (const char* simulated_only : {"--scenario", "--bus", "--no-plots"})
    ace_cmd->get_option(simulated_only)->excludes(link_option);
  std::string log_file, csv_dir;
  auto* log_cmd = app.add_subcommand("log", "run logs");
  log_cmd->require_subcommand(1);
  auto* csv_cmd = log_cmd->add_subcommand("csv", "one CSV per stream of LOG, into DIR");
  csv_cmd->add_option("LOG", log_file, "a .fflog file")->required();
  csv_cmd->add_option("DIR", csv_dir, "the folder for the CSV files")->required();

  if (const auto status = flatfloor::parse_command_line(app, argc, argv)) return *status;
  const int status =
      run_cmd->parsed()
          ? run(scenario, summary_json, out, bus, sensors, onboard_program, !no_plots)
      : ace_cmd->parsed() && !link_device.empty()
          ? ace_on_link(plan, vehicle, link_device, link_config, out, reposition)
      : ace_cmd->parsed() ? ace(plan, base, out, bus, reposition, !no_plots)
                          : log_csv(log_file, csv_dir);
  // The summary and the lists of files go to stdout: a write that failed there is a failure too.
  return flatfloor::log::finish_stdout(status, "flatfloor");
}
