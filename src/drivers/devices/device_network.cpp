#include "flatfloor/drivers/device_network.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace flatfloor::drivers {

using onboard::DeviceStatus;

namespace {
enum NodeIndex : std::size_t { counters_node, dacs_node, resolvers_node, inertial_node, nav_node };
}  // namespace

const char* to_string(Fault f) {
  switch (f) {
    case Fault::none: return "none";
    case Fault::heartbeat_lost: return "heartbeat lost";
    case Fault::node_stopped: return "node stopped";
    case Fault::emergency: return "emergency";
    case Fault::bus_off: return "bus-off";
    case Fault::read_back_mismatch: return "read-back mismatch";
    case Fault::send_failed: return "send failed";
  }
  return "?";
}

std::string DeviceNetwork::node_name(std::uint8_t id) const {
  const auto& n = config_.nodes;
  const char* job = id == n.counters     ? "the down-counter node"
                    : id == n.dacs       ? "the DAC node"
                    : id == n.resolvers  ? "the resolver node"
                    : id == n.inertial   ? "the gyro/accelerometer node"
                    : id == n.navigation ? "the navigation node"
                                         : "node";
  return id == 0 ? "the bus" : fmt::format("{} (0x{:02x})", job, id);
}

std::string DeviceNetwork::fault_report() const {
  if (fault_ == Fault::none) return {};
  std::string report = fmt::format("{}: {}", to_string(fault_), node_name(fault_node_));
  if (fault_ == Fault::emergency) report += fmt::format(", error code 0x{:04x}", fault_code_);
  return report + fmt::format(", at t = {:.3f} s", static_cast<double>(fault_time_.count()) * 1e-9);
}

DeviceNetwork::DeviceNetwork(can::Bus& bus, const NetworkConfig& config, Clock clock,
                             Waiter waiter)
    : bus_(bus), config_(config), clock_(std::move(clock)), waiter_(std::move(waiter)) {
  if (config_.heartbeat_period <= std::chrono::nanoseconds{} || config_.heartbeat_tolerance < 1.0)
    throw std::invalid_argument(
        "NetworkConfig: heartbeat_period must be positive and heartbeat_tolerance at least 1");
  const auto& ids = config_.nodes;
  const std::array<std::pair<const char*, std::uint8_t>, 5> named = {
      {{"counters", ids.counters}, {"dacs", ids.dacs}, {"resolvers", ids.resolvers},
       {"inertial", ids.inertial}, {"navigation", ids.navigation}}};
  for (std::size_t i = 0; i < named.size(); ++i) {
    if (named[i].second < 1 || named[i].second > 127)
      throw std::invalid_argument(std::string("NetworkConfig: node ID of ") + named[i].first + " is " +
                                  std::to_string(named[i].second) + ", expected 1..127");
    for (std::size_t j = 0; j < i; ++j)
      if (named[j].second == named[i].second)
        throw std::invalid_argument(std::string("NetworkConfig: node ID ") +
                                    std::to_string(named[i].second) + " given to both " +
                                    named[j].first + " and " + named[i].first);
  }
  if (!waiter_) waiter_ = [this](std::chrono::milliseconds t) { return bus_.wait_readable(t); };
  const auto& n = config_.nodes;
  nodes_ = {Node{n.counters, true}, Node{n.dacs, config_.motors},
            Node{n.resolvers, config_.motors}, Node{n.inertial, config_.inertial},
            Node{n.navigation, true}};
  // Every identifier of each node (its whole range, so that unknown ones are seen and counted),
  // 11-bit data frames only.
  std::vector<can::Filter> filters;
  for (auto& node : nodes_) {
    node.last_heartbeat = clock_();
    if (node.present)
      filters.push_back({node.id, node_mask | can::eff_flag | can::rtr_flag});
  }
  bus_.set_filters(filters);
  bus_.set_error_mask(can::error_class::all);
}

bool DeviceNetwork::send(const can::Frame& f) {
  if (bus_.send(f) == can::SendStatus::sent) return true;
  ++counters_.send_failures;
  latch(Fault::send_failed, 0);
  return false;
}

void DeviceNetwork::latch(Fault f, std::uint8_t node, std::uint16_t code) {
  if (fault_ != Fault::none) return;
  fault_ = f;
  fault_node_ = node;
  fault_code_ = code;
  fault_time_ = clock_();
}

// The commands that make every actuator safe; sent whatever the fault state.
void DeviceNetwork::send_safe() {
  if (bus_.send(encode_control(function::rpdo2, config_.nodes.counters, Control::all_off)) ==
      can::SendStatus::sent) {
    ++counter_commands_;
    loaded_ = 0;
  } else {
    ++counters_.send_failures;
  }
  if (!config_.motors) return;
  dac_previous_ = dac_written_;
  dac_written_ = {};
  dac_echoed_ = false;
  if (bus_.send(encode_dac_set(config_.nodes.dacs, dac_written_)) != can::SendStatus::sent)
    ++counters_.send_failures;
}

std::vector<std::uint8_t> DeviceNetwork::wait_for_nodes(std::chrono::milliseconds timeout) {
  const auto deadline = clock_() + timeout;
  for (;;) {
    const bool counters_up = nodes_[counters_node].heard;
    const bool dacs_up = !nodes_[dacs_node].present || nodes_[dacs_node].heard;
    while (auto f = bus_.receive()) handle(*f);
    // An actuator node is made safe as soon as it is up (it hears that), not at the wait's end:
    // after a restart of the executive its outputs may be the old process's.
    if (!counters_up && nodes_[counters_node].heard) devices_.counters.all_off();
    if (!dacs_up && nodes_[dacs_node].heard) devices_.dacs.set({});
    std::vector<std::uint8_t> silent;
    for (const auto& node : nodes_)
      if (node.present && !node.heard) silent.push_back(node.id);
    const auto now = clock_();
    if (silent.empty() || now >= deadline) return silent;
    waiter_(std::chrono::ceil<std::chrono::milliseconds>(deadline - now));
  }
}

void DeviceNetwork::sync() {
  ++counters_.cycles;
  sync_ = next_sync_counter(sync_);
  counter_commands_at_sync_ = counter_commands_;
  loaded_at_sync_ = loaded_;
  dac_written_at_sync_ = dac_written_;
  have_counter_status_ = have_dac_output_ = have_resolvers_ = have_fix_ = false;
  sample_bits_ = 0;
  samples_disagree_ = false;
  samples_ = {};
  send(encode_sync(sync_));
}

bool DeviceNetwork::have_samples() const {
  return samples_.count != 0 && !samples_disagree_ &&
         sample_bits_ == (1U << samples_.count) - 1U;
}

bool DeviceNetwork::cycle_complete() const {
  return have_counter_status_ && have_fix_ && (!config_.motors || (have_dac_output_ && have_resolvers_)) &&
         (!config_.inertial || have_samples());
}

bool DeviceNetwork::collect(std::chrono::milliseconds timeout) {
  const bool complete = wait_for([this] { return cycle_complete(); }, timeout);
  if (!complete) ++counters_.incomplete_cycles;
  return complete;
}

bool DeviceNetwork::wait_for(const std::function<bool()>& pred, std::chrono::milliseconds timeout) {
  const auto deadline = clock_() + timeout;
  for (;;) {
    poll();
    if (pred()) return true;
    const auto now = clock_();
    if (now >= deadline) return false;
    const auto left = std::chrono::ceil<std::chrono::milliseconds>(deadline - now);
    waiter_(left);
  }
}

void DeviceNetwork::poll() {
  while (auto f = bus_.receive()) handle(*f);
  const auto now = clock_();
  const auto limit = std::chrono::duration_cast<std::chrono::nanoseconds>(
      config_.heartbeat_period * config_.heartbeat_tolerance);
  for (const auto& node : nodes_) {
    if (!node.present || now - node.last_heartbeat <= limit) continue;
    if (fault_ == Fault::none) ++counters_.heartbeat_losses;
    latch(Fault::heartbeat_lost, node.id);
  }
}

bool DeviceNetwork::count(FrameError e) {
  if (e == FrameError::bad_length) ++counters_.bad_length;
  if (e == FrameError::out_of_range) ++counters_.out_of_range;
  return e == FrameError::none;
}

bool DeviceNetwork::current(std::uint8_t sync) {
  // Before the first SYNC (sync_ 0, the start-up wait) no answer is this cycle's.
  if (sync_ != 0 && sync == sync_) return true;
  ++counters_.stale;
  return false;
}

void DeviceNetwork::handle(const can::Frame& f) {
  if (f.error) return handle_error(f);
  ++counters_.frames;
  if (f.extended || f.remote) {
    ++counters_.bad_length;
    return;
  }
  const auto id = static_cast<std::uint8_t>(f.id & node_mask);
  const std::uint32_t code = f.id & function::mask;
  const auto node = std::find_if(nodes_.begin(), nodes_.end(),
                                 [id](const Node& n) { return n.present && n.id == id; });
  if (node == nodes_.end()) {
    ++counters_.unknown_id;
    return;
  }
  if (code == function::heartbeat) {
    NodeState state{};
    if (!count(decode_heartbeat(f, state))) return;
    ++counters_.heartbeats;
    node->heard = true;
    node->last_heartbeat = clock_();
    if (state == NodeState::stopped) latch(Fault::node_stopped, id);
    return;
  }
  if (code == function::emergency) {
    Emergency e;
    if (!count(decode_emergency(f, e))) return;
    ++counters_.emergencies;
    if (e.code != emergency_code::reset) latch(Fault::emergency, id, e.code);
    return;
  }
  switch (static_cast<NodeIndex>(node - nodes_.begin())) {
    case counters_node: return handle_counters(code, f);
    case dacs_node: return handle_dacs(code, f);
    case resolvers_node: return handle_resolvers(code, f);
    case inertial_node: return handle_inertial(code, f);
    case nav_node: return handle_navigation(code, f);
  }
}

void DeviceNetwork::handle_error(const can::Frame& f) {
  ++counters_.error_frames;
  const auto report = can::decode_error(f);
  if (!report) return;
  if (report->restarted) {
    // The controller is back on the bus (the kernel's restart-ms): make every actuator safe
    // again; the latched bus-off fault stays, so the executive stays aborted.
    ++counters_.restarts;
    bus_state_ = can::BusState::active;
    send_safe();
    return;
  }
  // Only these classes say what state the controller is in; a protocol or acknowledgement error
  // alone says nothing about it (its state reads active by default).
  if ((report->classes & (can::error_class::controller | can::error_class::bus_off)) == 0) return;
  bus_state_ = report->state;
  switch (report->state) {
    case can::BusState::active: break;
    case can::BusState::warning: ++counters_.error_warning; break;
    case can::BusState::passive: ++counters_.error_passive; break;
    case can::BusState::bus_off:
      ++counters_.bus_off;
      latch(Fault::bus_off, 0);
      break;
  }
}

void DeviceNetwork::handle_counters(std::uint32_t code, const can::Frame& f) {
  if (code == function::tpdo1) {
    CounterStatus s;
    if (!count(decode_counter_status(f, s)) || !current(s.sync)) return;
    have_counter_status_ = true;
    on_mask_ = s.on_mask;
    if (s.accepted != counter_commands_at_sync_ || (s.on_mask & ~loaded_at_sync_) != 0) {
      ++counters_.read_back_mismatches;
      latch(Fault::read_back_mismatch, config_.nodes.counters);
    }
  } else if (code == function::tpdo2) {
    CounterReadback r;
    if (!count(decode_counter_readback(f, r))) return;
    for (std::size_t k = 0; k < r.size; ++k) readback_[r.first_channel - 1 + k] = r.counts[k];
    readback_frames_ |= 1U << ((r.first_channel - 1) / readback_channels_per_frame);
  } else {
    ++counters_.unknown_id;
  }
}

void DeviceNetwork::handle_dacs(std::uint32_t code, const can::Frame& f) {
  if (code != function::tpdo1) {
    ++counters_.unknown_id;
    return;
  }
  DacOutput o;
  if (!count(decode_dac_output(f, o))) return;
  if (o.sync == 0) {  // the echo of a DAC_SET: of the last, or of the one before still in flight
    dac_echo_ = o.counts;
    if (o.counts == dac_written_) {
      dac_echoed_ = true;
      return;
    }
    if (o.counts == dac_previous_) return;
  } else {
    if (!current(o.sync)) return;
    have_dac_output_ = true;
    if (o.counts == dac_written_at_sync_) return;
  }
  ++counters_.read_back_mismatches;
  latch(Fault::read_back_mismatch, config_.nodes.dacs);
}

void DeviceNetwork::handle_resolvers(std::uint32_t code, const can::Frame& f) {
  if (code != function::tpdo1) {
    ++counters_.unknown_id;
    return;
  }
  ResolverAngles a;
  if (!count(decode_resolver_angles(f, a)) || !current(a.sync)) return;
  for (std::size_t k = 0; k < a.angle.size(); ++k) {
    // The shortest way round from the last angle: modulo-2^16 difference as a signed step.
    const auto step = static_cast<std::int16_t>(static_cast<std::uint16_t>(a.angle[k] - last_angle_[k]));
    resolver_counts_[k] = resolvers_seeded_ ? resolver_counts_[k] + step : std::int64_t{a.angle[k]};
  }
  last_angle_ = a.angle;
  resolvers_seeded_ = true;
  have_resolvers_ = true;
}

void DeviceNetwork::handle_inertial(std::uint32_t code, const can::Frame& f) {
  if (code != function::tpdo1) {
    ++counters_.unknown_id;
    return;
  }
  InertialSample s;
  if (!count(decode_inertial_sample(f, s)) || !current(s.sync)) return;
  // The sampler runs on its own clock: a cycle holds as many samples as it took since the last
  // SYNC, usually NSAMP (GYRBUF's 6), one more or less when the clocks drift. Frames of one SYNC
  // that disagree on the count leave the cycle incomplete.
  if (samples_.count != 0 && s.count != samples_.count) {
    samples_disagree_ = true;
    return;
  }
  for (std::size_t c = 0; c < s.value.size(); ++c) samples_.channel[c][s.index] = s.value[c];
  sample_bits_ |= 1U << s.index;
  samples_.count = s.count;
}

void DeviceNetwork::handle_navigation(std::uint32_t code, const can::Frame& f) {
  if (code != function::tpdo1) {
    ++counters_.unknown_id;
    return;
  }
  NavFix n;
  if (!count(decode_nav_fix(f, n)) || !current(n.sync)) return;
  have_fix_ = true;
  fix_valid_ = n.x != no_fix;
  fix_ = {static_cast<double>(n.x), static_cast<double>(n.y), static_cast<double>(n.heading)};
}

DeviceStatus DeviceNetwork::reading(bool have) const {
  if (fault_ != Fault::none) return DeviceStatus::failure;
  return have ? DeviceStatus::ok : DeviceStatus::not_ready;
}

// ---- the clients -------------------------------------------------------------------------------

DeviceStatus CanDownCounters::load(const onboard::JetBuffer& counts) {
  if (net_.fault_ != Fault::none) return DeviceStatus::failure;
  CounterLoad load;
  const auto flush = [&] {
    if (load.size == 0) return true;
    if (!net_.send(encode_counter_load(net_.config_.nodes.counters, load))) return false;
    net_.counter_commands_ = static_cast<std::uint16_t>(net_.counter_commands_ + load.size);
    for (std::size_t k = 0; k < load.size; ++k)
      net_.loaded_ |= std::uint64_t{1} << (load.records[k].channel - 1);
    load.size = 0;
    return true;
  };
  for (std::size_t k = 0; k < counts.size(); ++k) {
    if (counts[k] == 0) continue;
    load.records[load.size++] = {static_cast<std::uint8_t>(k + 1), counts[k]};
    if (load.size == load.records.size() && !flush()) return DeviceStatus::failure;
  }
  return flush() ? DeviceStatus::ok : DeviceStatus::failure;
}

DeviceStatus CanDownCounters::all_off() {
  if (!net_.send(encode_control(function::rpdo2, net_.config_.nodes.counters, Control::all_off)))
    return DeviceStatus::failure;
  ++net_.counter_commands_;
  net_.loaded_ = 0;
  return net_.fault_ == Fault::none ? DeviceStatus::ok : DeviceStatus::failure;
}

DeviceStatus CanDownCounters::read_back(onboard::JetBuffer& remaining) {
  if (net_.fault_ != Fault::none) return DeviceStatus::failure;
  net_.readback_frames_ = 0;
  if (!net_.send(encode_control(function::rpdo2, net_.config_.nodes.counters, Control::read_back)))
    return DeviceStatus::failure;
  ++net_.counter_commands_;
  constexpr std::uint32_t all = (1U << readback_frames) - 1U;
  if (!net_.wait_for([this] { return net_.readback_frames_ == all; },
                     net_.config_.read_back_timeout))
    return net_.reading(false);
  std::uint64_t counting = 0;
  for (std::size_t k = 0; k < net_.readback_.size(); ++k)
    if (net_.readback_[k] > 0) counting |= std::uint64_t{1} << k;
  if ((counting & ~net_.loaded_) != 0) {
    ++net_.counters_.read_back_mismatches;
    net_.latch(Fault::read_back_mismatch, net_.config_.nodes.counters);
  }
  remaining = net_.readback_;
  return net_.reading(true);
}

DeviceStatus CanDacs::set(const onboard::DacCounts& counts) {
  const bool safe = counts == onboard::DacCounts{};
  if (net_.fault_ != Fault::none && !safe) return DeviceStatus::failure;
  for (auto v : counts)
    if (v < -onboard::dac_limit || v > onboard::dac_limit) return DeviceStatus::failure;
  if (!net_.send(encode_dac_set(net_.config_.nodes.dacs, counts))) return DeviceStatus::failure;
  net_.dac_previous_ = net_.dac_written_;
  net_.dac_written_ = counts;
  net_.dac_echoed_ = false;
  return net_.reading(true);
}

DeviceStatus CanDacs::read_back(onboard::DacCounts& counts) {
  if (!net_.wait_for([this] { return net_.dac_echoed_; }, net_.config_.read_back_timeout))
    return net_.reading(false);
  counts = net_.dac_echo_;
  return net_.reading(true);
}

DeviceStatus CanResolvers::read(onboard::ResolverCounts& counts) {
  // The interface's counts are 32-bit: past 32768 turns they wrap modulo 2^32 (defined since
  // C++20), which the executive's per-cycle differences do not see.
  if (net_.have_resolvers_)
    for (std::size_t k = 0; k < counts.size(); ++k)
      counts[k] = static_cast<std::int32_t>(net_.resolver_counts_[k]);
  return net_.reading(net_.have_resolvers_);
}

DeviceStatus CanInertialSampler::read(onboard::InertialSamples& samples) {
  const bool have = net_.have_samples();
  if (have) samples = net_.samples_;
  return net_.reading(have);
}

DeviceStatus CanNavigation::read(onboard::NavigationFix& fix) {
  const bool have = net_.have_fix_ && net_.fix_valid_;
  if (have) fix = net_.fix_;
  return net_.reading(have);
}

}  // namespace flatfloor::drivers
