// flatfloor-calib LOG... -o RESULT [--fragment FILE] [--csv] [--plots DIR]: the gyro and
// accelerometer calibration from ACE runs (docs/calibration.md).

#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <optional>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "flatfloor/cli.hpp"
#include "flatfloor/log/output.hpp"
#include <fmt/format.h>

#include "flatfloor/calib/fit.hpp"
#include "flatfloor/calib/output.hpp"
#include "flatfloor/calib/readers.hpp"
#include "flatfloor/config/error.hpp"

namespace {

using namespace flatfloor;

// One line on stderr, rewritten in place on a terminal, once the fit has taken a second.
class ProgressLine {
 public:
  explicit ProgressLine(bool quiet) : quiet_(quiet), tty_(isatty(STDERR_FILENO) != 0) {}
  ~ProgressLine() { finish(); }

  void operator()(const calib::Progress& p) {
    if (quiet_ || p.elapsed < 1.0) return;
    if (tty_) {
      if (p.elapsed - printed_ < 0.2 && p.stage == stage_) return;
      fmt::print(stderr, "\rflatfloor-calib: {:<16} iteration {:3}  cost {:.6e}  {:6.1f} s ",
                 p.stage, p.iteration, p.cost, p.elapsed);
      std::fflush(stderr);
      shown_ = true;
    } else if (p.stage != stage_) {
      fmt::print(stderr, "flatfloor-calib: {} ({:.1f} s)\n", p.stage, p.elapsed);
    }
    printed_ = p.elapsed;
    stage_ = p.stage;
  }

  void finish() {
    if (shown_) fmt::print(stderr, "\n");
    shown_ = false;
  }

 private:
  bool quiet_;
  bool tty_;
  bool shown_ = false;
  double printed_ = 0.0;
  std::string stage_;
};

std::string plus_minus(const calib::Estimate& e) {
  if (e.fitted) return fmt::format("{:.6g} +/- {:.2g}", e.value, e.sigma);
  return std::isfinite(e.value) ? fmt::format("{:.6g} (not fitted)", e.value) : "not fitted";
}

void append(std::vector<calib::Run>& runs, std::vector<calib::Run>&& more) {
  runs.insert(runs.end(), std::make_move_iterator(more.begin()),
              std::make_move_iterator(more.end()));
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Calibrates TOM-B's gyro and accelerometers (scale, offset) and fits the thrust, "
               "its drop, the friction and the floor tilt from ACE runs (docs/calibration.md)."};
  std::vector<std::string> inputs;
  std::string result_file, fragment_file, plots_dir, vehicle_file;
  bool csv = false, quiet = false, no_jackknife = false;
  calib::FitOptions options;
  std::string loss = "huber";
  app.add_option("LOG", inputs, "run logs (or CSV files with --csv)")
      ->required()
      ->check(CLI::ExistingFile);
  app.add_option("-o,--output", result_file, "the result, JSON (docs/calibration.md, \"Output\")")
      ->required();
  app.add_option("--fragment", fragment_file,
                 "also write INITOM's SNRC/SNRB as a TOML fragment for flatfloor-onboard "
                 "--calibration");
  app.add_flag("--csv", csv, "the inputs are CSV files in the layout of docs/calibration.md");
  app.add_option("--plots", plots_dir, "write the CSV files tools/plot_calib.py plots into DIR");
  app.add_option("--vehicle", vehicle_file,
                 "the vehicle config the runs were flown with (config/vehicle.toml): needed to "
                 "read logs (NAVCAL/NAVOFF, the counters' tick, the firing tables); its "
                 "SNRC/SNRB stand in for a sensor the runs cannot calibrate")
      ->check(CLI::ExistingFile);
  app.add_option("--bin-width", options.bin_width,
                 "s: inertial samples are averaged over bins this long")
      ->check(CLI::Range(1e-4, 10.0));
  app.add_option("--loss", loss, "robust loss on the normalized residuals")
      ->check(CLI::IsMember({"huber", "cauchy", "none"}));
  app.add_option("--loss-scale", options.loss_scale,
                 "standard deviations where the loss leaves the square")
      ->check(CLI::Range(0.1, 100.0));
  app.add_flag("--no-jackknife", no_jackknife,
               "skip the jackknife (sigmas from the covariance alone)");
  app.add_option("--jackknife-groups", options.max_jackknife_groups,
                 "jackknife more runs than this in this many groups")
      ->check(CLI::Range(2, 10000));
  app.add_option("--threads", options.threads,
                 "threads: Ceres' for the fit, and the jackknife's groups that many at once")
      ->check(CLI::Range(1, 64));
  app.add_flag("-q,--quiet", quiet, "no progress line");
  if (const auto status = flatfloor::parse_command_line(app, argc, argv)) return *status;
  options.loss = loss == "huber"    ? calib::Loss::huber
                 : loss == "cauchy" ? calib::Loss::cauchy
                                    : calib::Loss::none;
  options.jackknife = !no_jackknife;

  try {
    std::optional<onboard::VehicleConfig> vehicle;
    if (!vehicle_file.empty()) {
      vehicle = onboard::load_vehicle_config(vehicle_file);
      options.prior_scale = vehicle->snrc;
    }
    std::vector<calib::Run> runs;
    for (const auto& input : inputs) {
      if (csv) {
        append(runs, calib::read_csv(input));
        continue;
      }
      if (!vehicle)
        throw calib::InputError("reading a log needs --vehicle FILE: the vehicle config it was "
                                "flown with (NAVCAL/NAVOFF, the counters' tick, the firing "
                                "tables)");
      const auto layout = calib::LogLayout::from_vehicle(*vehicle);
      auto read = calib::read_log(input, layout, options.segments);
      for (const auto& w : read.warnings) fmt::print(stderr, "warning: {}\n", w);
      append(runs, std::move(read.runs));
    }
    ProgressLine progress(quiet);
    options.progress = [&](const calib::Progress& p) { progress(p); };
    const auto result = calib::fit(runs, options);
    progress.finish();

    for (const auto& w : result.warnings) fmt::print(stderr, "warning: {}\n", w);
    std::size_t used = 0;
    for (const auto& r : result.runs) used += r.used;
    fmt::print("{} of {} runs used; reduced chi-square {:.3f}\n", used, result.runs.size(),
               result.reduced_chi_square);
    for (std::size_t i = 0; i < calib::parameter_count; ++i) {
      const auto& about = calib::info(static_cast<calib::Parameter>(i));
      fmt::print("  {:<22} {:<34} {}\n", about.name, plus_minus(result.estimates[i]), about.unit);
    }
    fmt::print("  accelerometer bias from run to run (1 sigma): x {:.2g}, y {:.2g} m/s^2\n",
               result.accel_bias_spread[0], result.accel_bias_spread[1]);
    fmt::print("{}\n", result.solver_brief);
    calib::write_result_json(result, inputs, result_file);
    if (!fragment_file.empty()) calib::write_fragment(result, vehicle, fragment_file);
    if (!plots_dir.empty()) calib::write_plot_data(result, plots_dir);
  } catch (const calib::InputError& e) {
    fmt::print(stderr, "flatfloor-calib: {}\n", e.what());
    return 1;
  } catch (const config::ConfigError& e) {
    fmt::print(stderr, "flatfloor-calib: {}\n", e.what());
    return 1;
  } catch (const std::exception& e) {
    fmt::print(stderr, "flatfloor-calib: {}\n", e.what());
    return 1;
  }
  return flatfloor::log::finish_stdout(0, "flatfloor-calib");
}
