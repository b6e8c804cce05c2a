#include "flatfloor/plant/nodes.hpp"

#include <algorithm>
#include <stdexcept>

#include "flatfloor/can/error_frame.hpp"

namespace flatfloor::plant {

using drivers::FrameError;
namespace function = drivers::function;

Node::Node(can::Bus& bus, std::uint8_t id, std::chrono::nanoseconds heartbeat_period,
           std::chrono::nanoseconds sync_timeout)
    : bus_(bus), id_(id), heartbeat_period_(heartbeat_period), sync_timeout_(sync_timeout) {
  // advance() sends one heartbeat per period elapsed: a zero period would never finish.
  if (heartbeat_period_ <= std::chrono::nanoseconds{})
    throw std::invalid_argument("node: heartbeat_period must be positive");
  if (sync_timeout_ < std::chrono::nanoseconds{})
    throw std::invalid_argument("node: sync_timeout must not be negative");
  // Everything addressed to this node's ID (unknown identifiers are counted), and SYNC.
  const std::array<can::Filter, 2> filters = {
      can::Filter{id, drivers::node_mask | can::eff_flag | can::rtr_flag},
      can::Filter{function::sync, can::sff_mask | can::eff_flag | can::rtr_flag}};
  bus_.set_filters(filters);
  bus_.set_error_mask(can::error_class::controller | can::error_class::bus_off);
  bus_.send(drivers::encode_heartbeat(id_, drivers::NodeState::boot_up));
}

bool Node::check(FrameError e) {
  if (e == FrameError::bad_length) ++counters_.bad_length;
  if (e == FrameError::out_of_range) ++counters_.out_of_range;
  return e == FrameError::none;
}

bool Node::poll() {
  bool any = false;
  while (auto f = bus_.receive()) {
    any = true;
    if (!alive_) continue;
    ++counters_.received;
    if (f->error) {
      ++counters_.error_frames;
      const auto report = can::decode_error(*f);
      if (report && report->state == can::BusState::bus_off) {
        ++counters_.bus_off;
        on_sync_lost();
      }
      continue;
    }
    if (f->extended || f->remote) {
      ++counters_.bad_length;
      continue;
    }
    if (f->id == function::sync) {
      std::uint8_t counter = 0;
      if (!check(drivers::decode_sync(*f, counter))) continue;
      ++counters_.syncs;
      since_sync_ = {};
      sync_lost_ = false;
      if (before_sync_) before_sync_();
      on_sync(counter);
      continue;
    }
    if (!on_command(f->id & function::mask, *f)) ++counters_.unknown_id;
  }
  return any;
}

void Node::advance(std::chrono::nanoseconds dt) {
  if (!alive_) return;
  since_heartbeat_ += dt;
  while (since_heartbeat_ >= heartbeat_period_) {
    since_heartbeat_ -= heartbeat_period_;
    send(drivers::encode_heartbeat(id_, drivers::NodeState::operational));
  }
  on_advance(dt);
  since_sync_ += dt;
  if (sync_timeout_ > std::chrono::nanoseconds{} && !sync_lost_ && since_sync_ > sync_timeout_ &&
      counters_.syncs > 0) {
    sync_lost_ = true;
    ++counters_.sync_timeouts;
    on_sync_lost();
  }
}

void Node::run(std::uint64_t frames, std::chrono::milliseconds timeout) {
  using clock = std::chrono::steady_clock;
  const auto start = clock::now();
  auto last = start;
  while (counters_.received < frames && clock::now() - start < timeout) {
    if (bus_.wait_readable(std::chrono::milliseconds(10))) poll();
    const auto now = clock::now();
    advance(now - last);
    last = now;
  }
}

void Node::send_emergency(std::uint16_t code, std::uint8_t error_register) {
  send(drivers::encode_emergency(id_, {code, error_register}));
}

DownCounterNode::DownCounterNode(can::Bus& bus, std::uint8_t id,
                                 std::chrono::nanoseconds heartbeat_period,
                                 std::chrono::nanoseconds tick, std::chrono::nanoseconds sync_timeout)
    : Node(bus, id, heartbeat_period, sync_timeout), tick_(tick) {
  if (tick_ <= std::chrono::nanoseconds{})
    throw std::invalid_argument("down counter node: tick must be positive");
}

bool DownCounterNode::on_command(std::uint32_t code, const can::Frame& f) {
  if (code == function::rpdo1) {
    drivers::CounterLoad load;
    if (!check(drivers::decode_counter_load(f, load)) || deaf_) return true;
    for (std::size_t k = 0; k < load.size; ++k)
      counts_[load.records[k].channel - 1] = load.records[k].count;
    accepted_ = static_cast<std::uint16_t>(accepted_ + load.size);
    counters_.accepted += load.size;
    loads_ += load.size;
    return true;
  }
  if (code == function::rpdo2) {
    drivers::Control c{};
    if (!check(drivers::decode_control(f, c)) || deaf_) return true;
    ++accepted_;
    ++counters_.accepted;
    if (c == drivers::Control::all_off) counts_ = {};
    if (c == drivers::Control::read_back) {
      for (std::size_t first = 0; first < counts_.size(); first += drivers::readback_channels_per_frame) {
        drivers::CounterReadback r;
        r.first_channel = static_cast<std::uint8_t>(first + 1);
        r.size = std::min(drivers::readback_channels_per_frame, counts_.size() - first);
        std::copy_n(counts_.begin() + static_cast<std::ptrdiff_t>(first), r.size, r.counts.begin());
        send(drivers::encode_counter_readback(id(), r));
      }
    }
    return true;
  }
  return false;
}

void DownCounterNode::on_sync(std::uint8_t counter) {
  drivers::CounterStatus s;
  for (std::size_t k = 0; k < counts_.size(); ++k)
    if (counts_[k] > 0) s.on_mask |= std::uint64_t{1} << k;
  s.accepted = accepted_;
  s.sync = counter;
  send(drivers::encode_counter_status(id(), s));
}

void DownCounterNode::on_advance(std::chrono::nanoseconds dt) {
  since_tick_ += dt;
  const auto ticks = since_tick_ / tick_;
  since_tick_ -= ticks * tick_;
  for (auto& c : counts_) c = static_cast<std::uint16_t>(c - std::min<std::int64_t>(c, ticks));
}

DacNode::DacNode(can::Bus& bus, std::uint8_t id, std::chrono::nanoseconds heartbeat_period,
                 std::chrono::nanoseconds sync_timeout)
    : Node(bus, id, heartbeat_period, sync_timeout) {}

bool DacNode::on_command(std::uint32_t code, const can::Frame& f) {
  if (code != function::rpdo1) return false;
  onboard::DacCounts c{};
  if (!check(drivers::decode_dac_set(f, c))) return true;
  output_ = c;
  ++counters_.accepted;
  send(drivers::encode_dac_output(id(), {reported(), 0}));
  return true;
}

void DacNode::on_sync(std::uint8_t counter) {
  send(drivers::encode_dac_output(id(), {reported(), counter}));
}

ResolverNode::ResolverNode(can::Bus& bus, std::uint8_t id, std::chrono::nanoseconds heartbeat_period,
                           int bits)
    : Node(bus, id, heartbeat_period),
      mask_(static_cast<std::uint16_t>(0xFFFFU << (16 - std::clamp(bits, 1, 16)))) {}

void ResolverNode::on_sync(std::uint8_t counter) {
  drivers::ResolverAngles a;
  for (std::size_t k = 0; k < a.angle.size(); ++k)
    a.angle[k] = static_cast<std::uint16_t>(static_cast<std::uint64_t>(position_[k]) & mask_);
  a.sync = counter;
  send(drivers::encode_resolver_angles(id(), a));
}

InertialNode::InertialNode(can::Bus& bus, std::uint8_t id, std::chrono::nanoseconds heartbeat_period)
    : Node(bus, id, heartbeat_period) {}

void InertialNode::add_sample(const std::array<std::int16_t, 3>& sample) {
  if (pending_.size() < onboard::max_inertial_samples) pending_.push_back(sample);
}

void InertialNode::on_sync(std::uint8_t counter) {
  for (std::size_t k = 0; k < pending_.size(); ++k)
    send(drivers::encode_inertial_sample(
        id(), {static_cast<std::uint8_t>(k), static_cast<std::uint8_t>(pending_.size()), counter,
               pending_[k]}));
  pending_.clear();
}

NavigationNode::NavigationNode(can::Bus& bus, std::uint8_t id, std::chrono::nanoseconds heartbeat_period)
    : Node(bus, id, heartbeat_period) {}

void NavigationNode::on_sync(std::uint8_t counter) {
  auto fix = fix_;
  fix.sync = counter;
  send(drivers::encode_nav_fix(id(), fix));
}

}  // namespace flatfloor::plant
