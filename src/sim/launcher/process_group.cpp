#include <fcntl.h>
#include <poll.h>
#include <sys/prctl.h>
#include <sys/resource.h>
#include <sys/signalfd.h>
#include <sys/wait.h>
#include <unistd.h>

#include <fmt/format.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <fstream>
#include <iterator>
#include <stdexcept>

#include "flatfloor/sim/launcher.hpp"

namespace flatfloor::sim {

namespace {

using Clock = std::chrono::steady_clock;

int open_cloexec(const std::filesystem::path& path, int flags) {
  const int fd = ::open(path.c_str(), flags | O_CLOEXEC, 0644);
  if (fd < 0)
    throw std::runtime_error(fmt::format("{}: cannot open: {}", path.string(), std::strerror(errno)));
  return fd;
}

// exit code, or 128 + the signal, as a shell reports it.
int status_of(int wait_status) {
  if (WIFEXITED(wait_status)) return WEXITSTATUS(wait_status);
  if (WIFSIGNALED(wait_status)) return 128 + WTERMSIG(wait_status);
  return 255;
}

}  // namespace

ProcessGroup::ProcessGroup(std::filesystem::path dir) : dir_(std::move(dir)) {
  sigset_t watched;
  sigemptyset(&watched);
  sigaddset(&watched, SIGCHLD);
  sigaddset(&watched, SIGINT);
  sigaddset(&watched, SIGTERM);
  if (sigprocmask(SIG_BLOCK, &watched, &old_mask_) != 0)
    throw std::runtime_error(fmt::format("sigprocmask: {}", std::strerror(errno)));
  signal_fd_ = signalfd(-1, &watched, SFD_CLOEXEC | SFD_NONBLOCK);
  if (signal_fd_ < 0) {
    const int e = errno;
    sigprocmask(SIG_SETMASK, &old_mask_, nullptr);
    throw std::runtime_error(fmt::format("signalfd: {}", std::strerror(e)));
  }
}

ProcessGroup::~ProcessGroup() {
  for (const auto& c : children_) {
    kill(c.pid, SIGKILL);
    waitpid(c.pid, nullptr, 0);
  }
  close(signal_fd_);
  // A SIGCHLD still pending would otherwise be delivered (and ignored) once unblocked; a pending
  // SIGINT or SIGTERM is meant to act as it would have without us.
  sigprocmask(SIG_SETMASK, &old_mask_, nullptr);
}

void ProcessGroup::start(const ProcessSpec& spec) {
  // Everything the child needs is made before fork: after it only async-signal-safe calls.
  std::vector<std::string> args{spec.program.string()};
  args.insert(args.end(), spec.args.begin(), spec.args.end());
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  const int null_in = open_cloexec("/dev/null", O_RDONLY);
  const int out = open_cloexec(dir_ / (spec.name + ".stdout"), O_WRONLY | O_CREAT | O_TRUNC);
  const int err = open_cloexec(dir_ / (spec.name + ".stderr"), O_WRONLY | O_CREAT | O_TRUNC);
  // The child writes errno here if exec fails; a successful exec closes it (O_CLOEXEC).
  int report[2];
  if (pipe2(report, O_CLOEXEC) != 0)
    throw std::runtime_error(fmt::format("pipe2: {}", std::strerror(errno)));
  const pid_t parent = getpid();

  const pid_t pid = fork();
  if (pid < 0) {
    const int e = errno;
    for (const int fd : {null_in, out, err, report[0], report[1]}) close(fd);
    throw std::runtime_error(fmt::format("{}: fork: {}", spec.name, std::strerror(e)));
  }
  if (pid == 0) {
    setpgid(0, 0);
    prctl(PR_SET_PDEATHSIG, SIGTERM);
    if (getppid() != parent) _exit(127);  // the launcher died before prctl took hold
    dup2(null_in, 0);
    dup2(out, 1);
    dup2(err, 2);
    for (const int fd : spec.keep_fds) fcntl(fd, F_SETFD, 0);
    sigprocmask(SIG_SETMASK, &old_mask_, nullptr);
    execv(argv[0], argv.data());
    const int e = errno;
    [[maybe_unused]] const auto n = write(report[1], &e, sizeof e);
    _exit(127);
  }
  for (const int fd : {null_in, out, err, report[1]}) close(fd);
  int exec_errno = 0;
  ssize_t n = 0;
  do {
    n = read(report[0], &exec_errno, sizeof exec_errno);
  } while (n < 0 && errno == EINTR);
  close(report[0]);
  if (n > 0) {
    waitpid(pid, nullptr, 0);
    throw std::runtime_error(fmt::format("{}: cannot run {}: {}", spec.name, spec.program.string(),
                                         std::strerror(exec_errno)));
  }
  children_.push_back({spec.name, pid});
}

std::optional<ProcessGroup::Event> ProcessGroup::reap_one() {
  for (auto it = children_.begin(); it != children_.end(); ++it) {
    int status = 0;
    rusage usage{};
    const pid_t r = wait4(it->pid, &status, WNOHANG, &usage);
    if (r != it->pid) continue;
    Event e;
    e.kind = Event::Kind::exited;
    e.name = it->name;
    e.status = status_of(status);
    const auto seconds = [](const timeval& t) {
      return static_cast<double>(t.tv_sec) + static_cast<double>(t.tv_usec) * 1e-6;
    };
    e.cpu_seconds = seconds(usage.ru_utime) + seconds(usage.ru_stime);
    cpu_seconds_[e.name] = e.cpu_seconds;
    children_.erase(it);
    return e;
  }
  return std::nullopt;
}

ProcessGroup::Event ProcessGroup::wait(std::chrono::milliseconds timeout) {
  const auto deadline = Clock::now() + timeout;
  for (;;) {
    // Exits first: SIGCHLD coalesces, so a pending one may stand for several children.
    if (auto e = reap_one()) return *e;
    const auto left =
        std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now()).count();
    if (left <= 0) return Event{};
    pollfd p{signal_fd_, POLLIN, 0};
    const int r = poll(&p, 1, static_cast<int>(std::min<long long>(left, 1000)));
    if (r < 0 && errno != EINTR)
      throw std::runtime_error(fmt::format("poll: {}", std::strerror(errno)));
    signalfd_siginfo info{};
    while (read(signal_fd_, &info, sizeof info) == static_cast<ssize_t>(sizeof info)) {
      if (info.ssi_signo == SIGINT || info.ssi_signo == SIGTERM) {
        Event e;
        e.kind = Event::Kind::signal;
        e.signal = static_cast<int>(info.ssi_signo);
        return e;
      }
    }
  }
}

std::vector<ProcessGroup::Event> ProcessGroup::stop_all(std::chrono::milliseconds grace) {
  std::vector<Event> exits;
  // SIGCONT after it: a stopped child handles its SIGTERM only once continued.
  for (const auto& c : children_) {
    kill(c.pid, SIGTERM);
    kill(c.pid, SIGCONT);
  }
  const auto deadline = Clock::now() + grace;
  while (!children_.empty()) {
    const auto left =
        std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now());
    if (left.count() <= 0) break;
    const auto e = wait(left);
    if (e.kind == Event::Kind::exited) exits.push_back(e);
  }
  for (const auto& c : children_) kill(c.pid, SIGKILL);
  while (!children_.empty()) {
    const auto e = wait(std::chrono::seconds(5));
    if (e.kind == Event::Kind::exited) exits.push_back(e);
  }
  return exits;
}

bool ProcessGroup::running(const std::string& name) const {
  return std::any_of(children_.begin(), children_.end(),
                     [&](const Child& c) { return c.name == name; });
}

std::size_t ProcessGroup::running_count() const { return children_.size(); }

std::vector<std::string> ProcessGroup::stopped() const {
  std::vector<std::string> names;
  for (const auto& c : children_) {
    std::ifstream in(fmt::format("/proc/{}/stat", c.pid));
    const std::string stat{std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
    // "pid (comm) S ...": the state follows the last ')', as comm may hold any character.
    const auto close = stat.rfind(')');
    if (close != std::string::npos && close + 2 < stat.size() &&
        (stat[close + 2] == 'T' || stat[close + 2] == 't'))
      names.push_back(c.name);
  }
  return names;
}

std::filesystem::path ProcessGroup::stderr_path(const std::string& name) const {
  return dir_ / (name + ".stderr");
}

}  // namespace flatfloor::sim
