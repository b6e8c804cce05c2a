// flatfloor-mainframe: the mainframe's batch interface (README, docs/omm-svx.md).
//   simulate [--dat DIR | --config FILE] --hand FILE --csv OUT [--integrator report|exact]
//            [--orbit-rate W]
//   svx [--dat DIR | --config FILE] --mode 0|1 --in STATES --out CMDS

#include "flatfloor/mainframe/batch.hpp"
#include "flatfloor/mainframe/svx.hpp"
#include "flatfloor/mainframe/svx_csv.hpp"

#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include <charconv>
#include <cmath>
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
};

// Strictly a decimal number: CLI11 would take "0x10" as 16 and let "1e-400" underflow to 0.
double parse_orbit_rate(const std::string& text) {
  double value = 0.0;
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), value);
  if (ec != std::errc() || end != text.data() + text.size())
    throw mf::ConfigError(
        fmt::format("--orbit-rate: expected a rate in rad/s as a decimal number, got \"{}\"", text));
  return value;
}

void print_summary(const mf::MainframeConfig& config, const std::vector<mf::SimulationRow>& rows,
                   const std::string& csv) {
  const auto& last = rows.back();
  const auto& p = last.state.position;
  const auto& q = last.state.quaternion;
  const double rotation = 2.0 * std::acos(std::min(1.0, std::abs(q[3])));
  fmt::print("flatfloor-mainframe simulate: {} major cycles ({:.1f} s), integrator {}, N = {}, "
             "orbit rate {:.9f} rad/s\n",
             rows.size() - 1, last.t,
             config.integrator == mf::Integrator::report ? "report" : "exact",
             config.model.minor_steps, mf::orbit_rate(config));
  fmt::print("  final position (LVF) x {:.6f} y {:.6f} z {:.6f} m, attitude {:.6f} rad from start\n",
             p.x(), p.y(), p.z(), rotation);
  fmt::print("  final command: yaw {:.4f} rad, X {:.4f} m, Y {:.4f} m, Z {:.4f} m, pitch {:.4f} "
             "rad, roll {:.4f} rad, mode {}\n",
             last.command.yaw, last.command.x, last.command.y, last.command.z,
             last.command.pitch, last.command.roll, static_cast<int>(last.command.mode));
  fmt::print("  wrote {} rows to {}\n", rows.size(), csv);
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

  CLI11_PARSE(app, argc, argv);

  try {
    if (simulate->parsed()) {
      auto config = sim_source.load();
      if (!integrator.empty()) config.integrator = mf::integrator_from_name(integrator, "--integrator");
      if (orbit_rate_option->count() > 0) config.orbit_rate = parse_orbit_rate(orbit_rate);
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
      fmt::print("flatfloor-mainframe svx: {} state vectors -> {}\n", states.size(),
                 commands_file);
    }
  } catch (const std::exception& e) {
    fmt::print(stderr, "flatfloor-mainframe: {}\n", e.what());
    return 1;
  }
  return 0;
}
