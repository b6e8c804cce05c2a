#include "flatfloor/sim/lockstep.hpp"

#include <poll.h>
#include <unistd.h>

#include <algorithm>
#include <csignal>
#include <cerrno>
#include <cstring>
#include <sstream>
#include <stdexcept>

namespace flatfloor::sim {
namespace {

volatile std::sig_atomic_t stop_asked = 0;

// A descriptor number as written on a command line: digits only, no sign, no overflow.
int parse_fd(const std::string& text, const std::string& option, const std::string& whole) {
  if (text.empty() || text.size() > 6 || text.find_first_not_of("0123456789") != std::string::npos)
    throw std::invalid_argument(option + " " + whole + ": '" + text +
                                "' is not a file descriptor (expected NAME:IN_FD:OUT_FD)");
  return std::stoi(text);
}

std::uint64_t parse_count(const std::string& text, const std::string& line) {
  if (text.empty() || text.size() > 20 || text.find_first_not_of("0123456789") != std::string::npos)
    throw std::runtime_error("lockstep: bad count '" + text + "' in '" + line + "'");
  errno = 0;
  const unsigned long long v = std::strtoull(text.c_str(), nullptr, 10);
  if (errno == ERANGE) throw std::runtime_error("lockstep: count out of range in '" + line + "'");
  return v;
}

// The "k=v" words after the fixed ones.
Counts parse_counts(std::istringstream& words, const std::string& line) {
  Counts counts;
  std::string word;
  while (words >> word) {
    const auto eq = word.find('=');
    if (eq == 0 || eq == std::string::npos)
      throw std::runtime_error("lockstep: expected key=count, got '" + word + "' in '" + line + "'");
    counts[word.substr(0, eq)] = parse_count(word.substr(eq + 1), line);
  }
  return counts;
}

void append_counts(std::string& out, const Counts& counts) {
  for (const auto& [key, value] : counts) {
    out += ' ';
    out += key;
    out += '=';
    out += std::to_string(value);
  }
}

}  // namespace

Endpoint parse_endpoint(const std::string& text, const std::string& option) {
  const auto first = text.find(':');
  const auto second = first == std::string::npos ? first : text.find(':', first + 1);
  if (first == 0 || second == std::string::npos)
    throw std::invalid_argument(option + " " + text + ": expected NAME:IN_FD:OUT_FD");
  Endpoint e;
  e.name = text.substr(0, first);
  if (e.name.find_first_of(" =.") != std::string::npos)
    throw std::invalid_argument(option + " " + text + ": the name may not contain ' ', '=' or '.'");
  e.in_fd = parse_fd(text.substr(first + 1, second - first - 1), option, text);
  e.out_fd = parse_fd(text.substr(second + 1), option, text);
  return e;
}

Tick parse_tick(const std::string& line) {
  std::istringstream words(line);
  std::string verb;
  words >> verb;
  Tick tick;
  if (verb == "end") {
    std::string extra;
    if (words >> extra) throw std::runtime_error("lockstep: unexpected '" + extra + "' after end");
    tick.end = true;
    return tick;
  }
  if (verb != "tick") throw std::runtime_error("lockstep: expected 'tick' or 'end', got '" + line + "'");
  std::string cycle, time;
  if (!(words >> cycle >> time))
    throw std::runtime_error("lockstep: expected 'tick CYCLE T_NS ...', got '" + line + "'");
  tick.cycle = parse_count(cycle, line);
  tick.time = std::chrono::nanoseconds(static_cast<std::int64_t>(parse_count(time, line)));
  tick.counts = parse_counts(words, line);
  return tick;
}

std::string format_tick(const Tick& tick) {
  if (tick.end) return "end";
  std::string out = "tick " + std::to_string(tick.cycle) + ' ' + std::to_string(tick.time.count());
  append_counts(out, tick.counts);
  return out;
}

std::pair<std::uint64_t, Counts> parse_done(const std::string& line) {
  std::istringstream words(line);
  std::string verb, cycle;
  if (!(words >> verb >> cycle) || verb != "done")
    throw std::runtime_error("lockstep: expected 'done CYCLE ...', got '" + line + "'");
  const auto k = parse_count(cycle, line);
  return {k, parse_counts(words, line)};
}

std::string format_done(std::uint64_t cycle, const Counts& own) {
  std::string out = "done " + std::to_string(cycle);
  append_counts(out, own);
  return out;
}

void request_stop() noexcept { stop_asked = 1; }

bool stop_requested() noexcept { return stop_asked != 0; }

void throw_if_stopped(const std::string& while_doing) {
  if (stop_requested())
    throw Stopped("stopped (SIGTERM or SIGINT, or the launcher died) while " + while_doing);
}

bool LineReader::take_line(std::string& line) {
  const auto nl = buffer_.find('\n');
  if (nl == std::string::npos) return false;
  line = buffer_.substr(0, nl);
  buffer_.erase(0, nl + 1);
  return true;
}

bool LineReader::fill() {
  char chunk[4096];
  for (;;) {
    const ssize_t n = ::read(fd_, chunk, sizeof chunk);
    if (n > 0) {
      buffer_.append(chunk, static_cast<std::size_t>(n));
      return true;
    }
    if (n == 0) throw std::runtime_error("lockstep: the peer closed its pipe (it exited)");
    if (errno == EINTR) continue;
    if (errno == EAGAIN) return false;
    throw std::runtime_error(std::string("lockstep: read: ") + std::strerror(errno));
  }
}

bool LineReader::try_read_line(std::string& line) {
  if (take_line(line)) return true;
  pollfd p{fd_, POLLIN, 0};
  while (::poll(&p, 1, 0) > 0) {
    if (!fill()) break;
    if (take_line(line)) return true;
  }
  return false;
}

std::string LineReader::read_line(std::chrono::milliseconds timeout) {
  std::string line;
  const auto give_up = std::chrono::steady_clock::now() + timeout;
  while (!take_line(line)) {
    throw_if_stopped("waiting on the lockstep pipe");
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
        give_up - std::chrono::steady_clock::now());
    if (left.count() <= 0)
      throw std::runtime_error("lockstep: no answer from the peer within " +
                               std::to_string(timeout.count()) + " ms");
    pollfd p{fd_, POLLIN, 0};
    // In slices: a stop's signal may come between the check above and the poll.
    const int r = ::poll(&p, 1, static_cast<int>(std::min(left, stop_slice).count()));
    if (r < 0 && errno != EINTR) throw std::runtime_error(std::string("lockstep: poll: ") + std::strerror(errno));
    if (r > 0) fill();
  }
  return line;
}

void write_line(int fd, const std::string& line) {
  const std::string out = line + '\n';
  std::size_t done = 0;
  while (done < out.size()) {
    const ssize_t n = ::write(fd, out.data() + done, out.size() - done);
    if (n < 0) {
      if (errno == EINTR) continue;
      throw std::runtime_error(std::string("lockstep: write: ") + std::strerror(errno));
    }
    done += static_cast<std::size_t>(n);
  }
}

// A peer that died must surface as an error naming it, not kill this process with SIGPIPE.
void ignore_sigpipe() { std::signal(SIGPIPE, SIG_IGN); }

Follower::Follower(const Endpoint& endpoint)
    : name_(endpoint.name), in_(endpoint.in_fd), out_fd_(endpoint.out_fd) {
  ignore_sigpipe();
}

Tick Follower::next(std::chrono::milliseconds timeout) { return parse_tick(in_.read_line(timeout)); }

void Follower::done(std::uint64_t cycle, const Counts& own_by_port) {
  Counts own;
  for (const auto& [port, value] : own_by_port) own[name_ + '.' + port] = value;
  write_line(out_fd_, format_done(cycle, own));
}

std::uint64_t count_of(const Counts& counts, const std::string& key) {
  const auto it = counts.find(key);
  return it == counts.end() ? 0 : it->second;
}

Leader::Leader(std::vector<Endpoint> followers) : followers_(std::move(followers)) {
  ignore_sigpipe();
  readers_.reserve(followers_.size());
  for (const auto& f : followers_) readers_.emplace_back(f.in_fd);
}

void Leader::tick(std::size_t i, std::uint64_t cycle, std::chrono::nanoseconds time) {
  Tick t;
  t.cycle = cycle;
  t.time = time;
  t.counts = counts_;
  write_line(followers_[i].out_fd, format_tick(t));
}

bool Leader::poll_done(std::size_t i, std::uint64_t cycle) {
  std::string line;
  if (!readers_[i].try_read_line(line)) return false;
  auto [k, counts] = parse_done(line);
  if (k != cycle)
    throw std::runtime_error("lockstep: " + followers_[i].name + " answered cycle " +
                             std::to_string(k) + ", expected " + std::to_string(cycle));
  const std::string prefix = followers_[i].name + '.';
  for (auto& [key, value] : counts) {
    if (key.rfind(prefix, 0) != 0)
      throw std::runtime_error("lockstep: " + followers_[i].name + " reported '" + key +
                               "', not one of its own totals");
    counts_[key] = value;
  }
  return true;
}

void Leader::end_all() {
  for (const auto& f : followers_) {
    try {
      write_line(f.out_fd, "end");
    } catch (const std::runtime_error&) {
      // A follower that already exited has nothing left to end.
    }
  }
}

}  // namespace flatfloor::sim
