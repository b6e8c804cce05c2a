#pragma once
// Lockstep across processes (docs/simulation.md, "Lockstep"): the plant owns the clock. Once a
// major cycle it sends each follower (mainframe, link emulator, on-board executive), in data-flow
// order, a tick; the follower first waits until it has received everything its peers have
// written to it so far, then does the work due at the tick's time, then answers done with the
// running totals of what it has written. Nothing waits on the wall clock except for a peer that
// has died (every wait has a timeout), so a run is deterministic and as fast as the machine.
//
// Wire format, one line each way per tick, ASCII, over a pipe pair the launcher creates:
//   plant -> follower   tick <cycle> <t_ns> [<key>=<count> ...]\n     (every total known so far)
//                       end\n                                        (finish cleanly and exit)
//   follower -> plant   done <cycle> [<key>=<count> ...]\n          (this follower's own totals)
// A key is "<follower>.<port>" (e.g. mainframe.link_tx, onboard.can_tx); a count is a running
// total of bytes (serial) or frames (CAN), never reset.

#include <chrono>
#include <cstdint>
#include <map>
#include <stdexcept>
#include <string>
#include <vector>

namespace flatfloor::sim {

using Counts = std::map<std::string, std::uint64_t>;

struct Tick {
  bool end = false;                 // "end": no more ticks
  std::uint64_t cycle = 0;          // 1, 2, ...
  std::chrono::nanoseconds time{0};  // simulation time of this major cycle: cycle x period
  Counts counts;                    // every peer's totals, as of this tick
};

// "NAME:IN_FD:OUT_FD" as given on a command line (--lockstep): the follower's name and the
// inherited pipe ends. Throws std::invalid_argument naming the option and what was expected.
struct Endpoint {
  std::string name;
  int in_fd = -1;
  int out_fd = -1;
};
Endpoint parse_endpoint(const std::string& text, const std::string& option);

// A line of the protocol; throws std::runtime_error naming what is wrong with it.
Tick parse_tick(const std::string& line);
std::string format_tick(const Tick& tick);
// "done <cycle> k=v ..." -> (cycle, counts).
std::pair<std::uint64_t, Counts> parse_done(const std::string& line);
std::string format_done(std::uint64_t cycle, const Counts& own);

// A stop asked for by a signal: SIGTERM or SIGINT, and the launcher's death, which reaches each
// process it started as SIGTERM (PR_SET_PDEATHSIG). Every lockstep wait of the process then ends
// within stop_slice, throwing Stopped: a stopped peer never answers, so waiting out a timeout
// would keep an orphan alive for it. request_stop is async-signal-safe (for a signal handler).
void request_stop() noexcept;
bool stop_requested() noexcept;
inline constexpr std::chrono::milliseconds stop_slice{100};
struct Stopped : std::runtime_error {
  using std::runtime_error::runtime_error;
};
// Throws Stopped, saying it happened `while` doing something, once a stop was asked for.
void throw_if_stopped(const std::string& while_doing);

// Reads whole lines from a file descriptor without blocking longer than asked.
class LineReader {
 public:
  explicit LineReader(int fd) : fd_(fd) {}
  // The next line (without '\n') once one is complete; throws std::runtime_error on EOF or when
  // `timeout` passes first (the peer died or hung), Stopped on a stop.
  std::string read_line(std::chrono::milliseconds timeout);
  // A complete line if one is ready now, else empty; throws on EOF.
  bool try_read_line(std::string& line);
  int fd() const { return fd_; }

 private:
  bool take_line(std::string& line);
  bool fill();  // one read(); false when nothing was ready
  int fd_;
  std::string buffer_;
};

// Writes one whole line; throws std::runtime_error if the peer is gone.
void write_line(int fd, const std::string& line);

// The follower's side.
class Follower {
 public:
  explicit Follower(const Endpoint& endpoint);
  const std::string& name() const { return name_; }
  // The next tick (or end); throws when the plant is gone or silent for `timeout`.
  Tick next(std::chrono::milliseconds timeout = std::chrono::seconds(30));
  // Answers the tick of `cycle` with this follower's totals; keys are prefixed with the name.
  void done(std::uint64_t cycle, const Counts& own_by_port);

 private:
  std::string name_;
  LineReader in_;
  int out_fd_;
};

// The total `key` in `counts`, 0 when that peer has not reported it yet.
std::uint64_t count_of(const Counts& counts, const std::string& key);

// The plant's side: one Peer per follower, ticked in the order given.
class Leader {
 public:
  explicit Leader(std::vector<Endpoint> followers);
  std::size_t size() const { return followers_.size(); }
  const Endpoint& follower(std::size_t i) const { return followers_[i]; }
  // Sends follower i its tick with every total known.
  void tick(std::size_t i, std::uint64_t cycle, std::chrono::nanoseconds time);
  // True once follower i answered `cycle` (its totals merged); false if not yet. Throws on a
  // wrong cycle or a dead follower.
  bool poll_done(std::size_t i, std::uint64_t cycle);
  int done_fd(std::size_t i) const { return readers_[i].fd(); }
  // "end" to every follower (errors ignored: a follower may already have exited).
  void end_all();
  const Counts& counts() const { return counts_; }

 private:
  std::vector<Endpoint> followers_;
  std::vector<LineReader> readers_;
  Counts counts_;
};

}  // namespace flatfloor::sim
