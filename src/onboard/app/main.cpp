// flatfloor-onboard: TOM-B's executive on the vehicle (docs/onboard.md). Loads the vehicle data
// and the link config, opens the devices and the link, applies the real-time settings asked for,
// and hands over to run_onboard. --check-config stops after the loading and checking, and says
// what would run.

#include <csignal>

#include <atomic>
#include <cmath>
#include <iostream>
#include <memory>
#include <optional>
#include <string>
#include <exception>
#include <future>
#include <thread>

#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include "flatfloor/cli.hpp"

#include "device_factory.hpp"
#include "flatfloor/can/socketcan.hpp"
#include "flatfloor/onboard/device_log.hpp"
#include "flatfloor/onboard/lockstep_clock.hpp"
#include "flatfloor/onboard/lockstep_driver.hpp"
#include "flatfloor/onboard/realtime.hpp"
#include "flatfloor/onboard/runner.hpp"

namespace {

using namespace flatfloor::onboard;
namespace link = flatfloor::link;
namespace sim = flatfloor::sim;

std::atomic<bool> terminate_requested{false};

extern "C" void on_terminate(int) {
  terminate_requested = true;
  sim::request_stop();  // in lockstep a stopped plant never ticks again
}

struct Options {
  std::string config;
  std::string calibration;  // flatfloor-calib's fragment: SNRC/SNRB over --config
  std::string link_config;
  std::string transport = "serial";
  std::string device;
  std::string interface;
  std::string devices = "can";
  std::string devices_interface = "can0";
  std::optional<double> period;
  double devices_timeout = 10.0;  // s
  std::optional<double> heartbeat_timeout;  // s
  RealtimeOptions realtime;
  std::string log;             // the device log (docs/onboard.md, "The device log")
  std::string lockstep;        // NAME:IN_FD:OUT_FD
  std::string lockstep_input;  // the peer total that feeds the link
  bool check_config = false;
};

// --check-config's account of the run the options and files describe, nothing opened.
void say_what_would_run(const Options& o, const VehicleConfig& vehicle,
                        const link::LinkConfig& link_config, const std::string& link_source) {
  std::cout << fmt::format("flatfloor-onboard: the configuration is valid; it would run:\n");
  std::cout << fmt::format("  vehicle data  {}{}: DOF {}, major cycle {} s, UL {}, UA {}\n",
                           o.config, o.calibration.empty() ? "" : " with " + o.calibration,
                           vehicle.dof, vehicle.major_cycle, vehicle.ul, vehicle.ua);
  const std::string link_path =
      o.transport == "serial"
          ? fmt::format("serial {} at {} baud", link_config.serial.device, link_config.serial.baud)
          : fmt::format("ISO-TP on CAN {}", link_config.can.interface);
  std::cout << fmt::format("  link          {} ({}), major cycle {} ms\n", link_path, link_source,
                           link_config.major_cycle_ms);
  std::cout << fmt::format(
      "  devices       {} on {}{}\n", o.devices, o.devices_interface,
      o.lockstep.empty() ? fmt::format(", waiting up to {} s for the nodes' heartbeats",
                                       o.devices_timeout)
                         : std::string(", in lockstep"));
  std::string realtime;
  if (o.realtime.cpu) realtime += fmt::format("CPU {}, ", *o.realtime.cpu);
  if (o.realtime.lock_memory) realtime += "mlockall, ";
  if (o.realtime.fifo_priority) realtime += fmt::format("SCHED_FIFO {}, ", *o.realtime.fifo_priority);
  std::cout << "  real time     "
            << (realtime.empty() ? "none asked" : realtime.substr(0, realtime.size() - 2)) << '\n';
  if (!o.log.empty()) std::cout << "  device log    " << o.log << '\n';
}

// Lockstep: the executive runs on its own thread against the plant's clock while this one
// answers the plant's ticks (docs/simulation.md).
RunResult run_in_lockstep(const Options& o, const RunContext& context, SerialTransport& serial,
                          LockstepClock& clock, const DeviceSet& devices) {
  sim::Follower follower(sim::parse_endpoint(o.lockstep, "--lockstep"));
  LockstepSerial link(serial, std::chrono::seconds(10));
  const RunContext in_lockstep{context.vehicle, context.link,      link,
                               context.devices, context.clock,     context.terminate,
                               context.log,     context.cycle_start, context.commands};
  std::promise<void> started;
  std::atomic<bool> finished{false};
  RunResult result = RunResult::terminated;
  std::exception_ptr failure;
  std::thread executive([&] {
    started.get_future().wait();
    try {
      result = run_onboard(in_lockstep);
    } catch (...) {
      failure = std::current_exception();
    }
    finished = true;
  });
  bool began = false;
  const auto begin = [&] {
    began = true;
    started.set_value();
  };
  try {
    drive_lockstep(follower,
                   LockstepPorts{link, o.lockstep_input, [&] { return serial.bytes_written(); },
                                 [&] { return devices.frames_sent(); }},
                   clock, terminate_requested, finished, begin);
  } catch (...) {
    // The plant is gone: the executive makes everything safe and stops.
    terminate_requested = true;
    clock.release();
    if (!began) begin();
    executive.join();
    throw;
  }
  executive.join();
  if (failure) std::rethrow_exception(failure);
  return result;
}

int run(const Options& o) {
  auto vehicle = load_vehicle_config(o.config);
  if (!o.calibration.empty()) apply_calibration(vehicle, o.calibration);
  auto link_config = o.link_config.empty() ? link::LinkConfig{} : link::load_link_config(o.link_config);
  const std::string link_source = o.link_config.empty() ? "the built-in link defaults" : o.link_config;
  if (!o.device.empty()) link_config.serial.device = o.device;
  if (!o.interface.empty()) link_config.can.interface = o.interface;
  if (o.period) {
    // Both ends run the same major cycle: the period goes into the hello, in whole milliseconds.
    // 1e-6 ms: the decimal a person types is not exactly 1000 times a double.
    const double ms = std::round(*o.period * 1000.0);
    if (!(ms >= 1.0 && ms <= 65535.0) || std::abs(*o.period * 1000.0 - ms) > 1e-6) {
      std::cerr << "flatfloor-onboard: --period " << *o.period
                << ": expected whole milliseconds from 0.001 to 65.535 s\n";
      return 2;
    }
    vehicle.major_cycle = *o.period;
    link_config.major_cycle_ms = static_cast<std::uint16_t>(ms);
    validate(vehicle, o.config + " with --period");
  }
  if (auto mismatch = config_mismatch(vehicle, o.config, link_config, link_source)) {
    std::cerr << "flatfloor-onboard: " << *mismatch << '\n';
    return 2;
  }

  const bool lockstep = !o.lockstep.empty();
  if (lockstep && (o.transport != "serial" || o.lockstep_input.empty())) {
    std::cerr << "flatfloor-onboard: --lockstep needs --transport serial and --lockstep-input KEY\n";
    return 2;
  }
  MonotonicClock monotonic;
  LockstepClock lockstep_clock;
  CycleClock& clock = lockstep ? static_cast<CycleClock&>(lockstep_clock) : monotonic;
  CollectBudget budget{lockstep};
  if (o.heartbeat_timeout) {
    if (!(*o.heartbeat_timeout >= vehicle.major_cycle && *o.heartbeat_timeout <= 60.0)) {
      std::cerr << "flatfloor-onboard: --heartbeat-timeout " << *o.heartbeat_timeout
                << ": expected s from one major cycle (" << vehicle.major_cycle << ") to 60\n";
      return 2;
    }
    budget.heartbeat_periods = *o.heartbeat_timeout / vehicle.major_cycle;
  }
  if (o.check_config) {
    say_what_would_run(o, vehicle, link_config, link_source);
    return 0;
  }
  const auto devices = make_devices(o.devices, o.devices_interface, vehicle, clock, budget);
  if (auto refused = apply_realtime(o.realtime)) {
    std::cerr << "flatfloor-onboard: " << *refused << '\n';
    return 2;
  }
  std::signal(SIGTERM, on_terminate);
  std::signal(SIGINT, on_terminate);
  // The nodes' boot-up (docs/onboard.md, "Devices"). In lockstep they beat only on the plant's
  // ticks, which wait for this program: there the launcher starts the plant first.
  if (!lockstep) {
    const auto timeout = std::chrono::duration_cast<std::chrono::milliseconds>(
        std::chrono::duration<double>(o.devices_timeout));
    const auto silent = devices->wait_for_nodes(timeout, terminate_requested, std::cerr);
    if (terminate_requested || !silent.empty()) {
      Executive::go_home(devices->devices());
      const auto result = silent.empty() ? RunResult::terminated : RunResult::hardware_failure;
      std::cerr << "flatfloor-onboard: "
                << (silent.empty() ? std::string(to_string(result)) + " while waiting for the devices"
                                   : "hardware failure: " + silent)
                << "; every thruster off, DACs at zero\n";
      return exit_status(result);
    }
  }

  std::unique_ptr<flatfloor::can::SocketCanBus> bus;
  std::unique_ptr<SerialTransport> serial;
  std::unique_ptr<LinkTransport> can_link;
  LinkTransport* transport = nullptr;
  if (o.transport == "serial") {
    serial = std::make_unique<SerialTransport>(link_config.serial, link_config.reconnect_interval);
    transport = serial.get();
  } else {
    bus = std::make_unique<flatfloor::can::SocketCanBus>(link_config.can.interface);
    can_link = std::make_unique<CanTransport>(*bus, link_config.isotp(link::Role::tom_b));
    transport = can_link.get();
  }

  std::unique_ptr<flatfloor::log::Writer> log_writer;
  std::unique_ptr<DeviceLog> device_log;
  if (!o.log.empty()) {
    log_writer = std::make_unique<flatfloor::log::Writer>(
        o.log, "flatfloor-onboard", flatfloor::log::loop_log_options(!o.lockstep.empty()));
    device_log = std::make_unique<DeviceLog>(*log_writer, devices->devices(), devices.get(), clock,
                                             std::chrono::duration_cast<std::chrono::nanoseconds>(
                                                 std::chrono::duration<double>(vehicle.major_cycle)));
  }
  Devices& driven = device_log ? device_log->devices() : devices->devices();
  CycleStart* cycle_start = device_log ? static_cast<CycleStart*>(device_log.get()) : devices.get();
  const RunContext context{vehicle,   link_config,          *transport, driven,
                           clock,     &terminate_requested, std::cerr,  cycle_start,
                           device_log.get()};
  RunResult result = RunResult::terminated;
  try {
    result = lockstep ? run_in_lockstep(o, context, *serial, lockstep_clock, *devices)
                      : run_onboard(context);
  } catch (const std::exception& e) {
    std::cerr << "flatfloor-onboard: " << e.what() << '\n';
    return exit_runtime_failure;
  }
  if (const auto fault = devices->fault_report(); result == RunResult::hardware_failure && !fault.empty())
    std::cerr << "flatfloor-onboard: the devices' fault: " << fault << '\n';
  return exit_status(result);
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"flatfloor-onboard: TOM-B's executive, one major cycle per period (docs/onboard.md)"};
  Options o;
  app.add_option("--config", o.config, "vehicle data (config/vehicle.toml)")
      ->required()
      ->check(CLI::ExistingFile);
  app.add_option("--calibration", o.calibration, "the sensors' SNRC/SNRB from flatfloor-calib "
                                                 "--fragment, laid over --config")
      ->check(CLI::ExistingFile);
  app.add_option("--link-config", o.link_config, "link configuration (config/link.toml); "
                                                 "defaults built in")
      ->check(CLI::ExistingFile);
  app.add_option("--transport", o.transport, "the link: serial or can")
      ->check(CLI::IsMember({"serial", "can"}));
  app.add_option("--device", o.device, "serial device of the link (default: link config serial.device)");
  app.add_option("--interface", o.interface, "CAN interface of the link (default: link config "
                                             "can.interface)");
  app.add_option("--devices", o.devices, "the device set: can (the CAN drivers)")
      ->check(CLI::IsMember({"can"}));
  app.add_option("--devices-interface", o.devices_interface, "CAN interface of the devices (the "
                                                            "host build: also udp:GROUP:PORT)");
  app.add_option("--devices-timeout", o.devices_timeout, "s to wait at start for every device "
                                                         "node's heartbeat (default 10; real time "
                                                         "only: in lockstep the plant starts first)")
      ->check(CLI::Range(0.001, 3600.0));
  app.add_option("--heartbeat-timeout", o.heartbeat_timeout, "s without a device node's heartbeat "
                                                             "before it is lost (default 2.5 major "
                                                             "cycles)");
  app.add_option("--period", o.period, "major cycle, s, whole ms (overrides the vehicle's MAJOR "
                                       "and the link's major_cycle)");
  app.add_option("--priority", o.realtime.fifo_priority, "run under SCHED_FIFO at this priority "
                                                         "(1..99)");
  app.add_flag("--mlockall", o.realtime.lock_memory, "lock every page in memory (mlockall)");
  app.add_option("--cpu", o.realtime.cpu, "pin the process to this CPU");
  app.add_option("--log", o.log, "write the commands the executive took and what it read from "
                                 "and wrote to its devices to this new run log (docs/log.md)");
  app.add_option("--lockstep", o.lockstep, "NAME:IN_FD:OUT_FD: the plant's clock through these "
                                           "pipes (docs/simulation.md)");
  app.add_option("--lockstep-input", o.lockstep_input, "with --lockstep: the peer total that "
                                                       "feeds the link, e.g. mainframe.link_tx");
  app.add_flag("--check-config", o.check_config, "load and check the files and options, say "
                                               "what would run and exit (0: valid, 2: not), "
                                               "opening nothing");
  if (const auto status = flatfloor::parse_command_line(app, argc, argv)) return *status;
  try {
    return run(o);
  } catch (const std::exception& e) {
    std::cerr << "flatfloor-onboard: " << e.what() << '\n';
    return 2;
  }
}
