#include "flatfloor/sim/launcher.hpp"

#include <fcntl.h>
#include <netinet/in.h>
#include <pty.h>
#include <sys/file.h>
#include <sys/socket.h>
#include <termios.h>
#include <unistd.h>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "flatfloor/can/open_bus.hpp"
#include "flatfloor/config/error.hpp"
#include "flatfloor/link/serial_port.hpp"
#include "flatfloor/log/log.hpp"
#include "flatfloor/log/output.hpp"

namespace flatfloor::sim {

namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

// The loopback multicast group of the userspace bus; runs are kept apart by their port.
constexpr const char* udp_group = "239.255.70.70";

// flatfloor-onboard's exits that are the vehicle making itself safe (runner.hpp): abort, hardware
// failure. flatfloor-plant's exit for a collision with the floor's edge.
constexpr int onboard_aborted = 3;
constexpr int onboard_hardware_failure = 4;
constexpr int plant_collision = 6;
// flatfloor-mainframe run's exit when TOM-B's telemetry said FLAG -1 (link_run.hpp).
constexpr int mainframe_saw_hardware_failure = 4;

std::string fd_arg(int fd) { return fmt::format("fd:{}", fd); }

std::string endpoint(const std::string& name, int in, int out) {
  return fmt::format("{}:{}:{}", name, in, out);
}

std::string number(double v) { return fmt::format("{}", v); }

// The descriptors a run creates; every one closes on exec unless a child is told to keep it.
class Descriptors {
 public:
  Descriptors() = default;
  Descriptors(const Descriptors&) = delete;
  Descriptors& operator=(const Descriptors&) = delete;
  ~Descriptors() {
    for (const int fd : fds_) close(fd);
  }

  int adopt(int fd) {
    fcntl(fd, F_SETFD, FD_CLOEXEC);
    fds_.push_back(fd);
    return fd;
  }

  // Raw from the start: a cooked pty would echo and hold back bytes written before its far end
  // opens it. The launcher keeps the slave open for the whole run, so the line never hangs up
  // while a process opens, closes or reopens its end.
  Wiring::Pty pty() {
    int master = -1;
    int slave = -1;
    char name[256] = {};
    if (openpty(&master, &slave, name, nullptr, nullptr) != 0)
      throw std::runtime_error(fmt::format("openpty: {}", std::strerror(errno)));
    adopt(master);
    adopt(slave);
    termios t{};
    tcgetattr(slave, &t);
    cfmakeraw(&t);
    tcsetattr(slave, TCSANOW, &t);
    return {master, name};
  }

  Wiring::Pipes pipes() {
    int tick[2];
    int done[2];
    if (pipe2(tick, O_CLOEXEC) != 0 || pipe2(done, O_CLOEXEC) != 0)
      throw std::runtime_error(fmt::format("pipe2: {}", std::strerror(errno)));
    for (const int fd : {tick[0], tick[1], done[0], done[1]}) fds_.push_back(fd);
    return {tick[0], tick[1], done[0], done[1]};
  }

  // The parent must not hold a follower's or the plant's pipe ends once they are handed over:
  // a peer's exit shows as end of file only when nobody else holds the other end.
  void close_fd(int fd) {
    const auto it = std::find(fds_.begin(), fds_.end(), fd);
    if (it == fds_.end()) return;
    close(fd);
    fds_.erase(it);
  }

 private:
  std::vector<int> fds_;
};

std::string last_line(const fs::path& file) {
  std::ifstream in(file);
  std::string line;
  std::string last;
  while (std::getline(in, line))
    if (!line.empty()) last = line;
  return last;
}

bool run_file(const fs::path& entry) {
  const auto name = entry.filename().string();
  if (fs::is_directory(entry)) return name == "csv" || name == "plots";
  if (name == "launch.txt" || name == run_lock_file) return true;
  for (const char* ext : {".fflog", ".stderr", ".stdout", ".json", ".toml"})
    if (entry.extension() == ext) return true;
  return false;
}

// Runs a helper (the plot tool) to its end; false with its last stderr line otherwise.
bool run_helper(const std::vector<std::string>& args, const fs::path& dir, const std::string& name,
                std::string& why) {
  ProcessGroup helper(dir);
  try {
    helper.start(ProcessSpec{name, args.front(), {args.begin() + 1, args.end()}, {}});
  } catch (const std::exception& e) {
    why = e.what();
    return false;
  }
  for (;;) {
    const auto e = helper.wait(std::chrono::minutes(2));
    if (e.kind == ProcessGroup::Event::Kind::exited) {
      if (e.status == 0) return true;
      why = fmt::format("exit {}: {}", e.status, last_line(helper.stderr_path(name)));
      return false;
    }
    helper.stop_all(std::chrono::seconds(2));
    why = e.kind == ProcessGroup::Event::Kind::signal ? "interrupted" : "took over 2 minutes";
    return false;
  }
}

using Event = ProcessGroup::Event;

std::string why(const ProcessGroup& group, const Event& e) {
  const auto line = last_line(group.stderr_path(e.name));
  return fmt::format("{} exited with status {}{}{}", e.name, e.status, line.empty() ? "" : ": ",
                     line);
}

// What the exits so far decide, if anything yet. The vehicle making itself safe comes first (the
// plant and the mainframe may end because of it), then the plant, the clock's owner. A follower
// that finishes cleanly decides nothing: in lockstep it may see the plant's "end" and exit before
// the plant does. Any other exit is a failure.
std::optional<Outcome> decide(const ProcessGroup& group, const std::vector<Event>& exits,
                              std::string& failure) {
  const auto find = [&](const char* name) -> const Event* {
    const auto it = std::find_if(exits.begin(), exits.end(),
                                 [&](const Event& e) { return e.name == name; });
    return it == exits.end() ? nullptr : &*it;
  };
  const auto* onboard = find("onboard");
  const auto* mainframe = find("mainframe");
  if ((onboard && (onboard->status == onboard_aborted ||
                   onboard->status == onboard_hardware_failure)) ||
      (mainframe && mainframe->status == mainframe_saw_hardware_failure))
    return Outcome::abort;
  const auto* plant = find("plant");
  if (plant && plant->status == 0) return Outcome::complete;
  if (plant && plant->status == plant_collision) return Outcome::collision;
  std::vector<std::string> failures;
  for (const auto& e : exits)
    if (e.status != 0) failures.push_back(why(group, e));
  if (failures.empty()) return std::nullopt;
  // Which one failed first cannot be told from the order of the exits (a peer sees a pipe close
  // before the kernel reports the exit): each says why in its own words.
  failure = fmt::format("{}", fmt::join(failures, "; "));
  return Outcome::failed;
}

// A stopped process (SIGSTOP, a debugger) answers nobody, and its peers then fail in their own
// words (the mainframe's lost telemetry): said first, so the blame falls where it belongs.
std::string stopped_note(const ProcessGroup& group) {
  const auto names = group.stopped();
  if (names.empty()) return "";
  return fmt::format("{} stopped answering: {} stopped (SIGSTOP or a debugger)",
                     fmt::join(names, ", "), names.size() == 1 ? "it is" : "they are");
}

// Waits until `done()` or `grace` has passed, adding every exit to `exits`; false on a signal.
template <class Done>
bool wait_for(ProcessGroup& group, std::chrono::milliseconds grace, std::vector<Event>& exits,
              Done&& done) {
  const auto deadline = Clock::now() + grace;
  while (!done() && Clock::now() < deadline) {
    const auto e =
        group.wait(std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now()));
    if (e.kind == Event::Kind::signal) return false;
    if (e.kind == Event::Kind::exited) exits.push_back(e);
  }
  return true;
}

// Watches the run until it is decided, then lets the processes that finish by themselves do so.
Outcome supervise(ProcessGroup& group, const Scenario& scenario, std::chrono::milliseconds grace,
                  RunRecord& record, std::ostream& progress) {
  std::vector<Event> exits;
  std::optional<Outcome> outcome;
  const auto interrupted = [&](const Event& e) {
    progress << fmt::format("flatfloor: {}: stopping the run\n",
                            e.signal == SIGINT ? "interrupted" : "terminated");
    return Outcome::interrupted;
  };
  while (!outcome) {
    auto e = group.wait(std::chrono::hours(24));
    // Several may have ended at once (a pending SIGCHLD stands for all): judged together.
    while (e.kind == Event::Kind::exited) {
      exits.push_back(e);
      e = group.wait(std::chrono::milliseconds(0));
    }
    if (e.kind == Event::Kind::signal) return interrupted(e);
    outcome = decide(group, exits, record.failure);
    if (outcome == Outcome::failed) {
      // The others are likely going down with it: their exits (an abort among them) decide.
      if (!wait_for(group, grace, exits, [&] { return group.running_count() == 0; }))
        return Outcome::interrupted;
      outcome = decide(group, exits, record.failure);
    }
  }
  if (*outcome == Outcome::failed) {
    if (const auto note = stopped_note(group); !note.empty()) {
      record.failure = fmt::format("{}; then {}", note, record.failure);
      progress << fmt::format("flatfloor: {}\n", note);
    }
  }
  for (const auto& e : exits)
    if (e.status != 0) progress << fmt::format("flatfloor: {}\n", why(group, e));
  const bool lockstep = scenario.clock == ClockMode::lockstep;
  const auto all_gone = [&] { return group.running_count() == 0; };
  if (*outcome == Outcome::complete && lockstep) {
    // The plant sent "end": each follower finishes by itself, and must do so cleanly.
    const std::size_t seen = exits.size();
    if (!wait_for(group, grace, exits, all_gone)) return Outcome::interrupted;
    for (std::size_t i = seen; i < exits.size(); ++i)
      if (exits[i].status != 0) progress << fmt::format("flatfloor: {}\n", why(group, exits[i]));
    const auto bad = std::find_if(exits.begin(), exits.end(),
                                  [](const Event& e) { return e.status != 0; });
    if (bad != exits.end()) {
      record.failure = why(group, *bad);
      return Outcome::failed;
    }
    if (!all_gone()) {
      record.failure = fmt::format("{} s after the plant's end a follower was still running",
                                   std::chrono::duration<double>(grace).count());
      progress << fmt::format("flatfloor: {}\n", record.failure);
      return Outcome::failed;
    }
  } else if (*outcome == Outcome::abort || (*outcome == Outcome::collision && lockstep)) {
    // The mainframe ends on TOM-B's -99 telemetry; in lockstep the plant ends the run and its
    // followers: their logs are then complete.
    const auto finished = [&] {
      return lockstep ? all_gone() : !group.running("mainframe");
    };
    if (!wait_for(group, grace, exits, finished)) return Outcome::interrupted;
  }
  return *outcome;
}

}  // namespace

std::vector<std::string> followers(const Scenario& scenario) {
  if (scenario.clock == ClockMode::realtime) return {};
  if (scenario.link.emulated()) return {"mainframe", "emu", "onboard"};
  return {"mainframe", "onboard"};
}

std::string emulator_config(const Scenario& s) {
  const auto& l = s.link;
  std::string outages;
  for (std::size_t i = 0; i < l.outages.size(); ++i)
    outages += fmt::format("{}[{}, {}]", i == 0 ? "" : ", ", number(l.outages[i].start),
                           number(l.outages[i].end));
  std::string out = fmt::format(
      "# Written by `flatfloor run` for scenario {} ({}): its [link] section. Whatever is not\n"
      "# here is the emulator's built-in default (config/link.toml documents them).\n"
      "[emulator]\nseed = {}\n",
      s.name, s.file.string(), l.seed);
  // A cut link carries nothing either way.
  for (const char* direction : {"uplink", "downlink"})
    out += fmt::format(
        "\n[emulator.{}]\ndelay = {}\njitter = {}\nbit_error_rate = {}\noutages = [{}]\n",
        direction, number(l.delay), number(l.jitter), number(l.bit_error_rate), outages);
  return out;
}

std::vector<ProcessSpec> plan(const Scenario& s, const Wiring& w, const fs::path& run_dir,
                              const fs::path& bin_dir) {
  const bool emulated = s.link.emulated();
  if (emulated != w.vehicle.has_value())
    throw std::logic_error("plan: an emulated link needs the vehicle's pty, a direct one none");
  const bool lockstep = s.clock == ClockMode::lockstep;
  const auto pipes = [&](const std::string& name) -> const Wiring::Pipes& {
    const auto it = w.lockstep.find(name);
    if (it == w.lockstep.end()) throw std::logic_error("plan: no lockstep pipes for " + name);
    return it->second;
  };
  const auto follow = [&](ProcessSpec& p, const std::string& name) {
    const auto& f = pipes(name);
    p.args.insert(p.args.end(), {"--lockstep", endpoint(name, f.tick_read, f.done_write)});
    p.keep_fds.insert(p.keep_fds.end(), {f.tick_read, f.done_write});
  };
  const std::string& link_config = s.link.config.string();
  std::vector<ProcessSpec> specs;

  ProcessSpec mainframe{"mainframe", bin_dir / "flatfloor-mainframe", {"run"}, {w.ground.master}};
  auto& ma = mainframe.args;
  if (!s.mainframe.commands.empty())
    ma.insert(ma.end(), {"--commands", s.mainframe.commands.string()});
  else
    ma.insert(ma.end(), {"--hand", s.mainframe.hand.string()});
  if (!s.mainframe.config.empty()) ma.insert(ma.end(), {"--config", s.mainframe.config.string()});
  if (!s.mainframe.dat.empty()) ma.insert(ma.end(), {"--dat", s.mainframe.dat.string()});
  if (!s.mainframe.integrator.empty()) ma.insert(ma.end(), {"--integrator", s.mainframe.integrator});
  if (!link_config.empty()) ma.insert(ma.end(), {"--link-config", link_config});
  ma.insert(ma.end(), {"--device", fd_arg(w.ground.master), "--log",
                       (run_dir / "mainframe.fflog").string()});
  if (lockstep) {
    follow(mainframe, "mainframe");
    ma.insert(ma.end(), {"--lockstep-input", emulated ? "emu.to_ground" : "onboard.link_tx"});
  }
  specs.push_back(std::move(mainframe));

  std::string vehicle_device = w.ground.slave;
  if (emulated) {
    ProcessSpec emu{"emu", bin_dir / "flatfloor-link-emu",
                    {"--config", (run_dir / "link-emu.toml").string(), "--ground", w.ground.slave,
                     "--vehicle", fd_arg(w.vehicle->master)},
                    {w.vehicle->master}};
    if (lockstep) {
      follow(emu, "emu");
      emu.args.insert(emu.args.end(), {"--lockstep-ground-input", "mainframe.link_tx",
                                       "--lockstep-vehicle-input", "onboard.link_tx"});
    }
    specs.push_back(std::move(emu));
    vehicle_device = w.vehicle->slave;
  }

  // With a calibration fragment the vehicle config is the run's own merged copy.
  const auto vehicle = s.onboard.calibration.empty() ? s.onboard.vehicle : run_dir / "vehicle.toml";
  ProcessSpec onboard{"onboard", bin_dir / "flatfloor-onboard", {}, {}};
  if (const auto& p = s.onboard.program; !p.empty())
    onboard = ProcessSpec{"onboard", p.front(), {p.begin() + 1, p.end()}, {}};
  auto& oa = onboard.args;
  oa.insert(oa.end(), {"--config", vehicle.string()});
  if (!link_config.empty()) oa.insert(oa.end(), {"--link-config", link_config});
  oa.insert(oa.end(), {"--device", vehicle_device, "--devices-interface", w.bus, "--log",
                       (run_dir / "onboard.fflog").string()});
  if (!s.onboard.sensors.empty()) oa.insert(oa.end(), {"--calibration", s.onboard.sensors.string()});
  if (lockstep) {
    follow(onboard, "onboard");
    oa.insert(oa.end(), {"--lockstep-input", emulated ? "emu.to_vehicle" : "mainframe.link_tx"});
  }
  specs.push_back(std::move(onboard));

  ProcessSpec plant{"plant", bin_dir / "flatfloor-plant", {}, {}};
  auto& pa = plant.args;
  if (!s.plant.config.empty()) pa.insert(pa.end(), {"--config", s.plant.config.string()});
  pa.insert(pa.end(), {"--bus", w.bus, "--duration", number(s.duration), "--log",
                       (run_dir / "plant.fflog").string(), "--summary-json",
                       (run_dir / "plant.json").string()});
  if (const auto& i = s.plant.initial)
    pa.insert(pa.end(), {"--initial", fmt::format("{},{},{}", number(i->x), number(i->y),
                                                  number(i->yaw))});
  for (const auto& f : s.plant.faults) pa.insert(pa.end(), {"--fault", f.text});
  for (const auto& name : followers(s)) {
    const auto& f = pipes(name);
    pa.insert(pa.end(), {"--follower", endpoint(name, f.done_read, f.tick_write)});
    plant.keep_fds.insert(plant.keep_fds.end(), {f.done_read, f.tick_write});
  }
  if (lockstep) pa.insert(pa.end(), {"--can-input", "onboard.can_tx"});
  // The device nodes are up before TOM-B's first SYNC in real time (in lockstep the first tick
  // waits in its pipe for the follower to start).
  specs.insert(specs.begin(), std::move(plant));
  return specs;
}

LinkRunReport run_on_link(const LinkRun& run, std::ostream& progress) {
  Held folder;
  if (run.run_dir_claim)
    clear_run_dir(run.run_dir, progress);
  else
    folder = prepare_run_dir(run.run_dir, progress);
  ProcessSpec mainframe{"mainframe", run.bin_dir / "flatfloor-mainframe",
                        {"run", "--commands", run.commands.string(), "--device", run.device,
                         "--duration", number(run.duration), "--log",
                         (run.run_dir / "mainframe.fflog").string()},
                        {}};
  if (!run.link_config.empty())
    mainframe.args.insert(mainframe.args.end(), {"--link-config", run.link_config.string()});
  // An inherited descriptor stays open across the exec; anything else the mainframe checks.
  if (const auto fd = link::inherited_descriptor(run.device)) mainframe.keep_fds.push_back(*fd);
  log::write_output(run.run_dir / "launch.txt", [&](std::ostream& lines) {
    lines << fmt::format("{} {}\n", mainframe.program.string(), fmt::join(mainframe.args, " "));
  });
  progress << fmt::format("flatfloor: {} s of commands to TOM-B on {}, in real time; logs in {}\n",
                          run.duration, run.device, run.run_dir.string());
  LinkRunReport report;
  const auto started = Clock::now();
  ProcessGroup group(run.run_dir);
  group.start(mainframe);
  for (;;) {
    const auto e = group.wait(std::chrono::hours(24));
    if (e.kind == Event::Kind::signal) {
      progress << "flatfloor: interrupted: the mainframe sends TOM-B its Stop\n";
      group.stop_all(run.stop_grace);
      report.outcome = Outcome::interrupted;
      break;
    }
    if (e.kind != Event::Kind::exited) continue;
    if (e.status == 0) {
      report.outcome = Outcome::complete;
    } else if (e.status == mainframe_saw_hardware_failure) {
      report.outcome = Outcome::abort;
      report.failure = why(group, e);
    } else {
      report.outcome = Outcome::failed;
      report.failure = why(group, e);
    }
    break;
  }
  report.wall_seconds = std::chrono::duration<double>(Clock::now() - started).count();
  return report;
}

Held& Held::operator=(Held&& other) noexcept {
  if (this != &other) {
    if (fd_ >= 0) close(fd_);
    fd_ = std::exchange(other.fd_, -1);
  }
  return *this;
}

Held::~Held() {
  if (fd_ >= 0) close(fd_);
}

Held claim_run_dir(const fs::path& dir) {
  std::error_code ec;
  if (!fs::exists(dir, ec)) {
    fs::create_directories(dir, ec);
    if (ec)
      throw std::runtime_error(fmt::format("{}: cannot create the run folder: {}", dir.string(),
                                           ec.message()));
  }
  if (!fs::is_directory(dir, ec))
    throw std::runtime_error(fmt::format("{}: is not a folder", dir.string()));
  // Before anything is cleared or written: a second run on the folder would empty it under the
  // first, which would then summarise the second's half-written logs.
  const auto lock_path = dir / run_lock_file;
  Held lock(::open(lock_path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644));
  if (lock.fd() < 0)
    throw std::runtime_error(fmt::format("{}: cannot open the run folder's lock: {}",
                                         lock_path.string(), std::strerror(errno)));
  if (flock(lock.fd(), LOCK_EX | LOCK_NB) != 0) {
    if (errno == EWOULDBLOCK)
      throw std::runtime_error(fmt::format(
          "{}: another run is using this folder (it holds {}); wait for it or choose another --out",
          dir.string(), lock_path.string()));
    throw std::runtime_error(fmt::format("{}: cannot lock: {}", lock_path.string(),
                                         std::strerror(errno)));
  }
  return lock;
}

void clear_run_dir(const fs::path& dir, std::ostream& progress) {
  std::vector<fs::path> entries;
  for (const auto& e : fs::directory_iterator(dir)) {
    if (!run_file(e.path()))
      throw std::runtime_error(fmt::format(
          "{}: holds {}, which no run writes; refusing to clear it (choose another --out)",
          dir.string(), e.path().filename().string()));
    if (e.path().filename() != run_lock_file) entries.push_back(e.path());
  }
  if (entries.empty()) return;
  progress << fmt::format("flatfloor: clearing {} (the previous run's {} files)\n", dir.string(),
                          entries.size());
  for (const auto& e : entries) fs::remove_all(e);
}

Held prepare_run_dir(const fs::path& dir, std::ostream& progress) {
  Held claim = claim_run_dir(dir);
  clear_run_dir(dir, progress);
  return claim;
}

std::vector<std::string> program_words(const std::string& command) {
  std::vector<std::string> words;
  std::istringstream in(command);
  for (std::string w; in >> w;) words.push_back(w);
  if (words.empty()) throw std::invalid_argument("--onboard-program: empty");
  auto& program = words.front();
  if (program.find('/') == std::string::npos) {
    const char* path = std::getenv("PATH");
    std::istringstream dirs(path ? path : "");
    std::string found;
    for (std::string d; found.empty() && std::getline(dirs, d, ':');)
      if (!d.empty() && access((fs::path(d) / program).c_str(), X_OK) == 0)
        found = (fs::path(d) / program).string();
    if (found.empty())
      throw std::invalid_argument(fmt::format("--onboard-program: {} is not on PATH", program));
    program = found;
  } else if (access(program.c_str(), X_OK) != 0) {
    throw std::invalid_argument(
        fmt::format("--onboard-program: cannot run {}: {}", program, std::strerror(errno)));
  }
  return words;
}

ChosenBus choose_bus(const std::string& requested) {
  if (requested != "udp") return {requested, {}};
  // The kernel hands out a UDP port no socket holds on 127.0.0.1, and this one keeps holding it
  // while the run lives: the bus's endpoints bind the group's address on that port (a different
  // address, so no conflict with this socket), and every other run asking is handed another port.
  // Closing it at once would let the kernel hand the port out again while the group is live.
  Held hold(socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0));
  if (hold.fd() < 0) throw std::runtime_error(fmt::format("socket: {}", std::strerror(errno)));
  sockaddr_in address{};
  address.sin_family = AF_INET;
  address.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  socklen_t size = sizeof address;
  if (bind(hold.fd(), reinterpret_cast<sockaddr*>(&address), sizeof address) != 0 ||
      getsockname(hold.fd(), reinterpret_cast<sockaddr*>(&address), &size) != 0)
    throw std::runtime_error(fmt::format("choosing a UDP port: {}", std::strerror(errno)));
  return {fmt::format("udp:{}:{}", udp_group, ntohs(address.sin_port)), std::move(hold)};
}

RunReport run_scenario(const Scenario& scenario, const LaunchOptions& options,
                       std::ostream& progress) {
  // Before anything is cleared or started: bad input loses nothing, and is said in one line.
  check_scenario_files(scenario);
  const ChosenBus bus = choose_bus(options.bus.empty() ? scenario.bus : options.bus);
  try {
    // Opened as the plant and TOM-B will open it: a group that is not one, a port out of range,
    // a CAN interface that is missing or down.
    can::open_bus(bus.spec);
  } catch (const std::exception& e) {
    throw config::ConfigError(options.bus.empty()
                                  ? fmt::format("{}: bus: {}", scenario.file.string(), e.what())
                                  : fmt::format("--bus {}: {}", options.bus, e.what()));
  }
  RunReport report;
  report.run_dir = options.run_dir.empty() ? fs::path("out") / scenario.name : options.run_dir;
  Held folder;
  if (options.run_dir_claim)
    clear_run_dir(report.run_dir, progress);
  else
    folder = prepare_run_dir(report.run_dir, progress);
  const auto& dir = report.run_dir;

  Descriptors fds;
  Wiring wiring;
  wiring.bus = bus.spec;
  wiring.ground = fds.pty();
  if (scenario.link.emulated()) {
    wiring.vehicle = fds.pty();
    log::write_output(dir / "link-emu.toml",
                      [&](std::ostream& out) { out << emulator_config(scenario); });
  }
  for (const auto& name : followers(scenario)) wiring.lockstep[name] = fds.pipes();
  if (!scenario.onboard.calibration.empty())
    log::write_output(dir / "vehicle.toml", [&](std::ostream& out) {
      out << calibrated_vehicle(scenario.onboard.vehicle, scenario.onboard.calibration);
    });
  const auto specs = plan(scenario, wiring, dir, options.bin_dir);

  // So that any process of the run can be started again by hand.
  log::write_output(dir / "launch.txt", [&](std::ostream& lines) {
    for (const auto& spec : specs)
      lines << fmt::format("{} {}\n", spec.program.string(), fmt::join(spec.args, " "));
  });
  progress << fmt::format("flatfloor: scenario {} ({} s, {}, bus {}{}) in {}\n", scenario.name,
                          scenario.duration, to_string(scenario.clock), wiring.bus,
                          scenario.link.emulated() ? ", through the link emulator" : "",
                          dir.string());

  RunRecord record;
  record.plant_log = dir / "plant.fflog";
  record.mainframe_log = dir / "mainframe.fflog";
  record.onboard_log = dir / "onboard.fflog";
  record.plant_summary = dir / "plant.json";
  const auto started = Clock::now();
  // In real time every process logs CLOCK_MONOTONIC (steady_clock's clock here): the run's
  // timeline starts now.
  if (scenario.clock == ClockMode::realtime)
    record.time_origin_ns = std::chrono::duration_cast<std::chrono::nanoseconds>(
                                started.time_since_epoch())
                                .count();
  {
    ProcessGroup group(dir);
    std::optional<Outcome> outcome;
    try {
      // All or none: a missing program is found before anything waits on it.
      for (const auto& spec : specs)
        if (access(spec.program.c_str(), X_OK) != 0)
          throw std::runtime_error(fmt::format("{}: cannot run {}: {}", spec.name,
                                               spec.program.string(), std::strerror(errno)));
      for (const auto& spec : specs) {
        group.start(spec);
        // Handed over: the parent keeps only the pty slaves (see Descriptors::pty).
        for (const int fd : spec.keep_fds) fds.close_fd(fd);
      }
    } catch (const std::exception& e) {
      outcome = Outcome::failed;
      record.failure = e.what();
      progress << fmt::format("flatfloor: {}\n", record.failure);
    }

    if (!outcome) outcome = supervise(group, scenario, options.stop_grace, record, progress);
    // Whatever still runs (real time, a fault, a failure, a signal) is told to stop.
    group.stop_all(options.stop_grace);
    record.outcome = *outcome;
    record.cpu_seconds = group.cpu_seconds();
  }
  record.wall_seconds = std::chrono::duration<double>(Clock::now() - started).count();

  report.summary = summarize(scenario, record);

  const fs::path csv = dir / "csv";
  fs::create_directories(csv);
  for (const auto& log : {record.plant_log, record.mainframe_log, dir / "onboard.fflog"}) {
    if (!fs::exists(log)) continue;
    try {
      std::string warning;
      log::write_csvs(log.string(), csv.string(), warning);
      if (!warning.empty()) report.warnings.push_back(fmt::format("{}: {}", log.string(), warning));
    } catch (const std::exception& e) {
      report.warnings.push_back(fmt::format("CSV from {}: {}", log.string(), e.what()));
    }
  }
  if (options.plots && !options.plot_tool.empty()) {
    std::string why;
    fs::create_directories(dir / "plots");
    // Debian's python3 is the one with python3-matplotlib; a python3 earlier on PATH (pyenv,
    // a venv) usually lacks it.
    const std::string python = access("/usr/bin/python3", X_OK) == 0 ? "/usr/bin/python3" : "";
    std::vector<std::string> args{"/usr/bin/env", "python3"};
    if (!python.empty()) args = {python};
    args.insert(args.end(), {options.plot_tool.string(), csv.string(), (dir / "plots").string()});
    if (!run_helper(args, dir, "plots", why))
      report.warnings.push_back(fmt::format("no plots ({} needs python3 with matplotlib): {}",
                                            options.plot_tool.string(), why));
  }
  return report;
}

}  // namespace flatfloor::sim
