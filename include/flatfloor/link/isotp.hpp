#pragma once
// Segmentation of link frames over classic CAN: ISO 15765-2 (ISO-TP) in userspace, normal
// addressing, so that the far end may be the kernel's ISO-TP socket (can-utils isotpsend and
// isotprecv). One CAN identifier per direction carries that end's data frames and its flow control
// for the other direction, as a kernel ISO-TP socket bound to (tx_id, rx_id) does.
//
// Frames (first byte: protocol control information):
//   single      0x0L  L = 1..7 data bytes follow
//   first       0x1H LL  12-bit length (8..4095), 6 data bytes follow
//   consecutive 0x2N  N = sequence number 1, 2, .. 15, 0, 1, ..; up to 7 data bytes
//   flow ctrl   0x3S BS ST  S = 0 continue, 1 wait, 2 overflow; BS block size; ST minimum gap
// Frames are sent at their minimal length (no padding, the kernel's default) and accepted padded
// or not. Every call is non-blocking; the caller polls with the current time.

#include <array>
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>

#include "flatfloor/can/bus.hpp"
#include "flatfloor/link/frame.hpp"

namespace flatfloor::link {

using IsoTpClock = std::chrono::steady_clock;

// The payload of the index-th CAN frame of a PDU, sent as if the peer's flow control let every
// frame through: index 0 is the single or first frame, index k the k-th consecutive frame. Returns
// the payload's length (the DLC).
std::size_t isotp_frame(std::span<const std::uint8_t> pdu, std::size_t index,
                        std::span<std::uint8_t, 8> out);
// How many CAN frames carry a PDU of this length.
std::size_t isotp_frame_count(std::size_t length);

// A PDU is one link frame, so reassembly needs no more room than the longest frame; a first frame
// that announces more is answered with flow control "overflow".
inline constexpr std::size_t isotp_max_pdu = max_frame_bytes;

struct IsoTpConfig {
  std::uint32_t tx_id = 0x100;  // this end's data and flow control
  std::uint32_t rx_id = 0x101;  // the peer's
  bool extended = false;        // 29-bit identifiers
  std::uint8_t block_size = 0;  // flow control sent: frames per block, 0 = no further control
  std::uint8_t st_min = 0;      // flow control sent: ISO 15765-2 STmin byte
  std::chrono::milliseconds n_bs{1000};  // longest wait for the peer's flow control
  std::chrono::milliseconds n_cr{1000};  // longest wait for the peer's next consecutive frame
  // Longest a due frame may wait for room on the bus (a bus that stays busy gives up the PDU).
  std::chrono::milliseconds n_as{1000};
  // N_WFTmax: flow-control "wait" frames taken in a row; one more gives up the PDU, so that a peer
  // that waits for ever cannot keep the channel sending (ISO 15765-2 leaves the value to the
  // application; 10 at the 1 s N_Bs bounds a stuck PDU to about 11 s).
  std::uint8_t n_wft_max = 10;
};

struct IsoTpCounters {
  std::uint64_t sent = 0;             // PDUs sent completely
  std::uint64_t received = 0;         // PDUs reassembled
  std::uint64_t timeouts = 0;         // N_As, N_Bs or N_Cr expired, or more than N_WFTmax waits
  std::uint64_t sequence_errors = 0;  // a consecutive frame out of order
  std::uint64_t overflows = 0;        // a first frame longer than isotp_max_pdu
  std::uint64_t refused = 0;          // the peer answered overflow, or sent a reserved status
  std::uint64_t malformed = 0;        // bad control byte, length or DLC, or out of context
  std::uint64_t busy = 0;             // send while a PDU was still in flight
  std::uint64_t bus_errors = 0;       // the bus refused a frame: the PDU was given up
  bool operator==(const IsoTpCounters&) const = default;
};

// The minimum gap an STmin byte asks for (ISO 15765-2: reserved values mean 127 ms).
std::chrono::microseconds decode_st_min(std::uint8_t st_min);

// Reassembly of the peer's PDUs from the payloads of its CAN frames; shared by the channel and by
// the dissector, which only listens.
class IsoTpReceiver {
 public:
  enum class Event {
    none,
    first_frame,  // a multi-frame PDU started: flow control is due
    block_done,   // a block of block_size frames arrived: flow control is due
    complete,     // pdu() holds a PDU
    overflow,     // a PDU too long: flow control "overflow" is due
  };

  explicit IsoTpReceiver(std::uint8_t block_size = 0) : block_size_(block_size) {}
  Event on_frame(std::span<const std::uint8_t> data, IsoTpClock::time_point now,
                 IsoTpCounters& counters);
  // Gives up a reception whose next frame is overdue.
  void expire(IsoTpClock::time_point now, std::chrono::milliseconds n_cr, IsoTpCounters& counters);
  std::span<const std::uint8_t> pdu() const { return {buffer_.data(), length_}; }
  bool receiving() const { return receiving_; }
  std::optional<IsoTpClock::time_point> deadline(std::chrono::milliseconds n_cr) const;

 private:
  Event start(std::span<const std::uint8_t> data, IsoTpClock::time_point now,
              IsoTpCounters& counters);
  Event next(std::span<const std::uint8_t> data, IsoTpClock::time_point now,
             IsoTpCounters& counters);

  std::uint8_t block_size_;
  std::array<std::uint8_t, isotp_max_pdu> buffer_{};
  std::size_t length_ = 0;    // announced
  std::size_t received_ = 0;  // so far
  std::uint8_t next_sn_ = 0;
  std::uint8_t in_block_ = 0;
  bool receiving_ = false;
  IsoTpClock::time_point last_{};
};

class IsoTpChannel {
 public:
  // Sets the bus's filters to the peer's identifier only.
  IsoTpChannel(can::Bus& bus, IsoTpConfig config);

  // Starts sending; false (and counted as busy) while a PDU is in flight, false for a PDU longer
  // than isotp_max_pdu or empty.
  bool send(std::span<const std::uint8_t> pdu, IsoTpClock::time_point now);

  // Reads every waiting CAN frame, sends what is due, expires timeouts; calls
  // on_pdu(std::span<const std::uint8_t>) for each PDU completed.
  template <class OnPdu>
  void poll(IsoTpClock::time_point now, OnPdu&& on_pdu) {
    while (auto frame = bus_.receive()) {
      if (handle(*frame, now)) on_pdu(receiver_.pdu());
    }
    transmit(now);
    expire(now);
  }

  bool sending() const { return state_ != State::idle; }
  // When poll next has something to do without a frame arriving (a gap, a timeout).
  std::optional<IsoTpClock::time_point> next_deadline() const;
  const IsoTpCounters& counters() const { return counters_; }

 private:
  enum class State { idle, send_first, wait_flow_control, send_consecutive };

  bool handle(const can::Frame& frame, IsoTpClock::time_point now);
  void on_flow_control(std::span<const std::uint8_t> data, IsoTpClock::time_point now);
  void send_flow_control(std::uint8_t status);
  void transmit(IsoTpClock::time_point now);
  void expire(IsoTpClock::time_point now);
  can::SendStatus put(std::span<const std::uint8_t> payload);

  can::Bus& bus_;
  IsoTpConfig config_;
  IsoTpReceiver receiver_;
  IsoTpCounters counters_;

  State state_ = State::idle;
  std::array<std::uint8_t, isotp_max_pdu> pdu_{};
  std::size_t length_ = 0;
  std::size_t index_ = 0;  // next CAN frame of the PDU
  std::uint8_t block_left_ = 0;  // frames left in the block, 0 = unlimited
  std::chrono::microseconds gap_{0};
  std::uint8_t waits_ = 0;  // flow-control "wait" frames since the last first frame or block
  IsoTpClock::time_point due_{};  // next frame to send, or the flow-control deadline
};

}  // namespace flatfloor::link
