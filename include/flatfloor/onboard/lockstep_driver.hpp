#pragma once
// flatfloor-onboard --lockstep (docs/simulation.md): the plant's ticks are the executive's clock.
// The program's main thread reads the ticks and advances a LockstepClock; the executive runs on a
// second thread, exactly as on the vehicle, and cannot tell. Before each major cycle the link
// waits for every byte the plant says its peer has written, so the command a cycle uses never
// depends on how fast the other processes ran.

#include <atomic>
#include <chrono>
#include <cstdint>
#include <functional>
#include <string>

#include "flatfloor/onboard/link_transport.hpp"
#include "flatfloor/onboard/lockstep_clock.hpp"
#include "flatfloor/sim/lockstep.hpp"

namespace flatfloor::onboard {

// The serial link in lockstep: poll() first waits until the bytes read reach the expected total.
class LockstepSerial final : public LinkTransport {
 public:
  // Waiting longer than `timeout` (a peer died) throws std::runtime_error naming the totals.
  LockstepSerial(SerialTransport& serial, std::chrono::milliseconds timeout);
  // Set by the tick's thread before the clock advances (release), read by the executive's.
  void expect(std::uint64_t total_bytes) { expected_.store(total_bytes, std::memory_order_release); }

  bool send(const link::Frame& frame) override { return serial_.send(frame); }
  void poll(FrameSink& sink) override;
  void flush(FrameSink& sink, std::chrono::milliseconds budget) override { serial_.flush(sink, budget); }
  link::LinkCounters framing() const override { return serial_.framing(); }

 private:
  SerialTransport& serial_;
  std::chrono::milliseconds timeout_;
  std::atomic<std::uint64_t> expected_{0};
};

struct LockstepPorts {
  LockstepSerial& link;
  std::string link_input_key;                  // the peer total feeding the link (--lockstep-input)
  std::function<std::uint64_t()> link_tx;      // bytes the executive has written to the link
  std::function<std::uint64_t()> can_tx;       // CAN frames the device drivers have sent
};

// Answers ticks until "end" (then sets `terminate` and releases the clock) or until `finished`
// is set by the executive's thread (the run ended on its own: the current tick is answered with
// the final totals). `started` is called once the first tick has been taken, for the executive's
// thread to begin: it starts at t = 0 and runs its first major cycle at the first tick, one period on. Throws std::runtime_error when the plant is gone.
void drive_lockstep(sim::Follower& follower, const LockstepPorts& ports, LockstepClock& clock,
                    std::atomic<bool>& terminate, const std::atomic<bool>& finished,
                    const std::function<void()>& started);

}  // namespace flatfloor::onboard
