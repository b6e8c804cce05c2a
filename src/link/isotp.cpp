#include "flatfloor/link/isotp.hpp"

#include <algorithm>

namespace flatfloor::link {
namespace {

constexpr std::uint8_t pci_single = 0x0;
constexpr std::uint8_t pci_first = 0x1;
constexpr std::uint8_t pci_consecutive = 0x2;
constexpr std::uint8_t pci_flow_control = 0x3;
constexpr std::uint8_t fc_continue = 0x0;
constexpr std::uint8_t fc_wait = 0x1;
constexpr std::uint8_t fc_overflow = 0x2;
constexpr std::size_t single_max = 7;
constexpr std::size_t first_data = 6;
constexpr std::size_t consecutive_data = 7;

std::uint8_t pci(std::span<const std::uint8_t> data) { return data[0] >> 4; }

}  // namespace

std::size_t isotp_frame_count(std::size_t length) {
  if (length <= single_max) return 1;
  return 1 + (length - first_data + consecutive_data - 1) / consecutive_data;
}

std::size_t isotp_frame(std::span<const std::uint8_t> pdu, std::size_t index,
                        std::span<std::uint8_t, 8> out) {
  std::size_t from = 0;
  std::size_t header = 1;
  if (index == 0 && pdu.size() <= single_max) {
    out[0] = static_cast<std::uint8_t>((pci_single << 4) | pdu.size());
  } else if (index == 0) {
    out[0] = static_cast<std::uint8_t>((pci_first << 4) | (pdu.size() >> 8));
    out[1] = static_cast<std::uint8_t>(pdu.size() & 0xFFU);
    header = 2;
  } else {
    out[0] = static_cast<std::uint8_t>((pci_consecutive << 4) | (index & 0x0FU));
    from = first_data + (index - 1) * consecutive_data;
  }
  const std::size_t n = std::min(can::max_dlc - header, pdu.size() - from);
  std::copy_n(pdu.begin() + static_cast<long>(from), n, out.begin() + static_cast<long>(header));
  return header + n;
}

std::chrono::microseconds decode_st_min(std::uint8_t st_min) {
  if (st_min <= 0x7F) return std::chrono::milliseconds(st_min);
  if (st_min >= 0xF1 && st_min <= 0xF9) return std::chrono::microseconds(100 * (st_min - 0xF0));
  return std::chrono::milliseconds(0x7F);
}

IsoTpReceiver::Event IsoTpReceiver::on_frame(std::span<const std::uint8_t> data,
                                             IsoTpClock::time_point now,
                                             IsoTpCounters& counters) {
  if (data.empty()) {
    ++counters.malformed;
    return Event::none;
  }
  switch (pci(data)) {
    case pci_single:
    case pci_first:
      if (receiving_) {
        // ISO 15765-2: a new PDU interrupts the unfinished one, which is lost.
        ++counters.malformed;
        receiving_ = false;
      }
      return start(data, now, counters);
    case pci_consecutive: return next(data, now, counters);
    case pci_flow_control: return Event::none;  // flow control for the other direction
    default: ++counters.malformed; return Event::none;
  }
}

IsoTpReceiver::Event IsoTpReceiver::start(std::span<const std::uint8_t> data,
                                          IsoTpClock::time_point now, IsoTpCounters& counters) {
  if (pci(data) == pci_single) {
    const std::size_t length = data[0] & 0x0FU;
    // Length 0 is CAN FD's escape to a longer single frame: not classic CAN.
    if (length == 0 || length > single_max || length > data.size() - 1) {
      ++counters.malformed;
      return Event::none;
    }
    std::copy_n(data.begin() + 1, length, buffer_.begin());
    length_ = length;
    ++counters.received;
    return Event::complete;
  }
  const std::size_t length = (static_cast<std::size_t>(data[0] & 0x0FU) << 8) |
                             (data.size() > 1 ? data[1] : 0);
  if (data.size() != can::max_dlc || length <= single_max) {
    ++counters.malformed;
    return Event::none;
  }
  if (length > isotp_max_pdu) {
    ++counters.overflows;
    return Event::overflow;
  }
  std::copy_n(data.begin() + 2, first_data, buffer_.begin());
  length_ = length;
  received_ = first_data;
  next_sn_ = 1;
  in_block_ = 0;
  receiving_ = true;
  last_ = now;
  return Event::first_frame;
}

IsoTpReceiver::Event IsoTpReceiver::next(std::span<const std::uint8_t> data,
                                         IsoTpClock::time_point now, IsoTpCounters& counters) {
  if (!receiving_) {
    ++counters.malformed;
    return Event::none;
  }
  if ((data[0] & 0x0FU) != next_sn_) {
    ++counters.sequence_errors;
    receiving_ = false;
    return Event::none;
  }
  const std::size_t n = std::min(consecutive_data, length_ - received_);
  if (data.size() - 1 < n) {
    ++counters.malformed;
    receiving_ = false;
    return Event::none;
  }
  std::copy_n(data.begin() + 1, n, buffer_.begin() + static_cast<long>(received_));
  received_ += n;
  next_sn_ = static_cast<std::uint8_t>((next_sn_ + 1) & 0x0FU);
  last_ = now;
  if (received_ == length_) {
    receiving_ = false;
    ++counters.received;
    return Event::complete;
  }
  if (block_size_ != 0 && ++in_block_ == block_size_) {
    in_block_ = 0;
    return Event::block_done;
  }
  return Event::none;
}

void IsoTpReceiver::expire(IsoTpClock::time_point now, std::chrono::milliseconds n_cr,
                           IsoTpCounters& counters) {
  if (receiving_ && now - last_ > n_cr) {
    ++counters.timeouts;
    receiving_ = false;
  }
}

std::optional<IsoTpClock::time_point> IsoTpReceiver::deadline(std::chrono::milliseconds n_cr) const {
  if (!receiving_) return std::nullopt;
  return last_ + n_cr + std::chrono::microseconds(1);
}

IsoTpChannel::IsoTpChannel(can::Bus& bus, IsoTpConfig config)
    : bus_(bus), config_(config), receiver_(config.block_size) {
  const can::Filter only_peer{
      config.rx_id | (config.extended ? can::eff_flag : 0U),
      can::eff_flag | can::rtr_flag | (config.extended ? can::eff_mask : can::sff_mask)};
  bus_.set_filters(std::span<const can::Filter>(&only_peer, 1));
}

bool IsoTpChannel::send(std::span<const std::uint8_t> pdu, IsoTpClock::time_point now) {
  if (state_ != State::idle) {
    ++counters_.busy;
    return false;
  }
  if (pdu.empty() || pdu.size() > isotp_max_pdu) return false;
  std::copy(pdu.begin(), pdu.end(), pdu_.begin());
  length_ = pdu.size();
  index_ = 0;
  state_ = State::send_first;
  due_ = now;
  transmit(now);
  return true;
}

bool IsoTpChannel::handle(const can::Frame& frame, IsoTpClock::time_point now) {
  if (frame.error || frame.remote || frame.extended != config_.extended ||
      frame.id != config_.rx_id) {
    return false;
  }
  const std::span<const std::uint8_t> data(frame.data.data(), frame.dlc);
  if (!data.empty() && pci(data) == pci_flow_control) {
    on_flow_control(data, now);
    return false;
  }
  switch (receiver_.on_frame(data, now, counters_)) {
    case IsoTpReceiver::Event::first_frame:
    case IsoTpReceiver::Event::block_done: send_flow_control(fc_continue); return false;
    case IsoTpReceiver::Event::overflow: send_flow_control(fc_overflow); return false;
    case IsoTpReceiver::Event::complete: return true;
    case IsoTpReceiver::Event::none: return false;
  }
  return false;
}

void IsoTpChannel::on_flow_control(std::span<const std::uint8_t> data, IsoTpClock::time_point now) {
  if (state_ != State::wait_flow_control || data.size() < 3) {
    ++counters_.malformed;
    return;
  }
  switch (data[0] & 0x0FU) {
    case fc_continue:
      block_left_ = data[1];
      gap_ = decode_st_min(data[2]);
      state_ = State::send_consecutive;
      due_ = now;
      return;
    case fc_wait:
      if (++waits_ > config_.n_wft_max) {
        ++counters_.timeouts;
        state_ = State::idle;
        return;
      }
      due_ = now + config_.n_bs;
      return;
    default:  // overflow, or a reserved status: the peer will not take this PDU
      ++counters_.refused;
      state_ = State::idle;
  }
}

void IsoTpChannel::send_flow_control(std::uint8_t status) {
  const std::array<std::uint8_t, 3> fc = {
      static_cast<std::uint8_t>((pci_flow_control << 4) | status), config_.block_size,
      config_.st_min};
  put(fc);
}

can::SendStatus IsoTpChannel::put(std::span<const std::uint8_t> payload) {
  can::Frame frame;
  frame.id = config_.tx_id;
  frame.extended = config_.extended;
  frame.dlc = static_cast<std::uint8_t>(payload.size());
  std::copy(payload.begin(), payload.end(), frame.data.begin());
  return bus_.send(frame);
}

void IsoTpChannel::transmit(IsoTpClock::time_point now) {
  const std::size_t count = isotp_frame_count(length_);
  const std::span<const std::uint8_t> pdu(pdu_.data(), length_);
  while ((state_ == State::send_first || state_ == State::send_consecutive) && now >= due_) {
    std::array<std::uint8_t, can::max_dlc> out{};
    const std::size_t size = isotp_frame(pdu, index_, out);
    const can::SendStatus status = put(std::span<const std::uint8_t>(out.data(), size));
    if (status == can::SendStatus::busy) return;  // the queue is full: try again next poll
    if (status == can::SendStatus::error) {
      ++counters_.bus_errors;
      state_ = State::idle;
      return;
    }
    ++index_;
    if (index_ == count) {
      ++counters_.sent;
      state_ = State::idle;
    } else if (index_ == 1 || (block_left_ != 0 && --block_left_ == 0)) {
      state_ = State::wait_flow_control;
      waits_ = 0;
      due_ = now + config_.n_bs;
    } else {
      due_ = now + gap_;
    }
  }
}

void IsoTpChannel::expire(IsoTpClock::time_point now) {
  // A frame still unsent N_As after it was due: transmit found the bus busy all that time.
  const bool sending_overdue = (state_ == State::send_first || state_ == State::send_consecutive) &&
                               now > due_ + config_.n_as;
  if ((state_ == State::wait_flow_control && now > due_) || sending_overdue) {
    ++counters_.timeouts;
    state_ = State::idle;
  }
  receiver_.expire(now, config_.n_cr, counters_);
}

std::optional<IsoTpClock::time_point> IsoTpChannel::next_deadline() const {
  std::optional<IsoTpClock::time_point> deadline = receiver_.deadline(config_.n_cr);
  if (state_ != State::idle) {
    const auto own = state_ == State::wait_flow_control ? due_ + std::chrono::microseconds(1) : due_;
    deadline = deadline ? std::min(*deadline, own) : own;
  }
  return deadline;
}

}  // namespace flatfloor::link
