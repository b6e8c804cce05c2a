#include "flatfloor/drivers/protocol.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <string_view>
#include <utility>

namespace flatfloor::drivers {

namespace {

can::Frame frame(std::uint32_t id, std::uint8_t dlc) {
  can::Frame f;
  f.id = id;
  f.dlc = dlc;
  return f;
}

void put16(can::Frame& f, std::size_t at, std::uint16_t v) {
  f.data[at] = static_cast<std::uint8_t>(v & 0xFF);
  f.data[at + 1] = static_cast<std::uint8_t>(v >> 8);
}
std::uint16_t get16(const can::Frame& f, std::size_t at) {
  return static_cast<std::uint16_t>(f.data[at] | (f.data[at + 1] << 8));
}
std::int16_t gets16(const can::Frame& f, std::size_t at) {
  return static_cast<std::int16_t>(get16(f, at));
}

// The checks every decoder makes first: a data frame with one of the allowed lengths.
bool shape_ok(const can::Frame& f, std::uint8_t dlc) { return !f.remote && !f.error && f.dlc == dlc; }

bool sync_ok(std::uint8_t s) { return s <= max_sync_counter; }

}  // namespace

can::Frame encode_sync(std::uint8_t counter) {
  auto f = frame(function::sync, 1);
  f.data[0] = counter;
  return f;
}

FrameError decode_sync(const can::Frame& f, std::uint8_t& counter) {
  if (!shape_ok(f, 1)) return FrameError::bad_length;
  if (f.data[0] == 0 || f.data[0] > max_sync_counter) return FrameError::out_of_range;
  counter = f.data[0];
  return FrameError::none;
}

can::Frame encode_heartbeat(std::uint8_t node, NodeState state) {
  auto f = frame(cob_id(function::heartbeat, node), 1);
  f.data[0] = static_cast<std::uint8_t>(state);
  return f;
}

FrameError decode_heartbeat(const can::Frame& f, NodeState& state) {
  if (!shape_ok(f, 1)) return FrameError::bad_length;
  const auto s = static_cast<NodeState>(f.data[0]);
  if (s != NodeState::boot_up && s != NodeState::stopped && s != NodeState::operational &&
      s != NodeState::pre_operational)
    return FrameError::out_of_range;
  state = s;
  return FrameError::none;
}

can::Frame encode_emergency(std::uint8_t node, const Emergency& e) {
  auto f = frame(cob_id(function::emergency, node), 8);
  put16(f, 0, e.code);
  f.data[2] = e.error_register;
  return f;
}

FrameError decode_emergency(const can::Frame& f, Emergency& e) {
  if (!shape_ok(f, 8)) return FrameError::bad_length;
  e.code = get16(f, 0);
  e.error_register = f.data[2];
  return FrameError::none;
}

can::Frame encode_counter_load(std::uint8_t node, const CounterLoad& load) {
  auto f = frame(cob_id(function::rpdo1, node), static_cast<std::uint8_t>(3 * load.size));
  for (std::size_t k = 0; k < load.size; ++k) {
    f.data[3 * k] = load.records[k].channel;
    put16(f, 3 * k + 1, load.records[k].count);
  }
  return f;
}

FrameError decode_counter_load(const can::Frame& f, CounterLoad& load) {
  if (!shape_ok(f, 3) && !shape_ok(f, 6)) return FrameError::bad_length;
  CounterLoad out;
  out.size = f.dlc / 3U;
  for (std::size_t k = 0; k < out.size; ++k) {
    out.records[k] = {f.data[3 * k], get16(f, 3 * k + 1)};
    const auto& r = out.records[k];
    if (r.channel < 1 || r.channel > onboard::jet_channel_count || r.count == 0)
      return FrameError::out_of_range;
  }
  load = out;
  return FrameError::none;
}

can::Frame encode_control(std::uint32_t function_code, std::uint8_t node, Control c) {
  auto f = frame(cob_id(function_code, node), 1);
  f.data[0] = static_cast<std::uint8_t>(c);
  return f;
}

FrameError decode_control(const can::Frame& f, Control& c) {
  if (!shape_ok(f, 1)) return FrameError::bad_length;
  const auto v = static_cast<Control>(f.data[0]);
  if (v != Control::all_off && v != Control::read_back) return FrameError::out_of_range;
  c = v;
  return FrameError::none;
}

can::Frame encode_counter_status(std::uint8_t node, const CounterStatus& s) {
  auto f = frame(cob_id(function::tpdo1, node), 8);
  for (std::size_t k = 0; k < 5; ++k) f.data[k] = static_cast<std::uint8_t>(s.on_mask >> (8 * k));
  put16(f, 5, s.accepted);
  f.data[7] = s.sync;
  return f;
}

FrameError decode_counter_status(const can::Frame& f, CounterStatus& s) {
  if (!shape_ok(f, 8)) return FrameError::bad_length;
  CounterStatus out;
  for (std::size_t k = 0; k < 5; ++k) out.on_mask |= std::uint64_t{f.data[k]} << (8 * k);
  out.accepted = get16(f, 5);
  out.sync = f.data[7];
  if (out.sync == 0 || !sync_ok(out.sync)) return FrameError::out_of_range;
  s = out;
  return FrameError::none;
}

can::Frame encode_counter_readback(std::uint8_t node, const CounterReadback& r) {
  auto f = frame(cob_id(function::tpdo2, node), static_cast<std::uint8_t>(1 + 2 * r.size));
  f.data[0] = r.first_channel;
  for (std::size_t k = 0; k < r.size; ++k) put16(f, 1 + 2 * k, r.counts[k]);
  return f;
}

FrameError decode_counter_readback(const can::Frame& f, CounterReadback& r) {
  if (f.remote || f.error || f.dlc < 1) return FrameError::bad_length;
  const std::uint8_t first = f.data[0];
  if (first < 1 || first > onboard::jet_channel_count || (first - 1) % readback_channels_per_frame)
    return FrameError::out_of_range;
  const std::size_t size = std::min<std::size_t>(readback_channels_per_frame,
                                                 onboard::jet_channel_count - first + 1);
  if (f.dlc != 1 + 2 * size) return FrameError::bad_length;
  r.first_channel = first;
  r.size = size;
  for (std::size_t k = 0; k < size; ++k) r.counts[k] = get16(f, 1 + 2 * k);
  return FrameError::none;
}

namespace {
bool dac_in_range(const onboard::DacCounts& c) {
  for (auto v : c)
    if (v < -onboard::dac_limit || v > onboard::dac_limit) return false;
  return true;
}
void put_dacs(can::Frame& f, const onboard::DacCounts& c) {
  for (std::size_t k = 0; k < c.size(); ++k) put16(f, 2 * k, static_cast<std::uint16_t>(c[k]));
}
onboard::DacCounts get_dacs(const can::Frame& f) {
  onboard::DacCounts c{};
  for (std::size_t k = 0; k < c.size(); ++k) c[k] = gets16(f, 2 * k);
  return c;
}
}  // namespace

can::Frame encode_dac_set(std::uint8_t node, const onboard::DacCounts& counts) {
  auto f = frame(cob_id(function::rpdo1, node), 6);
  put_dacs(f, counts);
  return f;
}

FrameError decode_dac_set(const can::Frame& f, onboard::DacCounts& counts) {
  if (!shape_ok(f, 6)) return FrameError::bad_length;
  const auto c = get_dacs(f);
  if (!dac_in_range(c)) return FrameError::out_of_range;
  counts = c;
  return FrameError::none;
}

can::Frame encode_dac_output(std::uint8_t node, const DacOutput& o) {
  auto f = frame(cob_id(function::tpdo1, node), 7);
  put_dacs(f, o.counts);
  f.data[6] = o.sync;
  return f;
}

FrameError decode_dac_output(const can::Frame& f, DacOutput& o) {
  if (!shape_ok(f, 7)) return FrameError::bad_length;
  const auto c = get_dacs(f);
  if (!dac_in_range(c) || !sync_ok(f.data[6])) return FrameError::out_of_range;
  o = {c, f.data[6]};
  return FrameError::none;
}

can::Frame encode_resolver_angles(std::uint8_t node, const ResolverAngles& a) {
  auto f = frame(cob_id(function::tpdo1, node), 7);
  for (std::size_t k = 0; k < a.angle.size(); ++k) put16(f, 2 * k, a.angle[k]);
  f.data[6] = a.sync;
  return f;
}

FrameError decode_resolver_angles(const can::Frame& f, ResolverAngles& a) {
  if (!shape_ok(f, 7)) return FrameError::bad_length;
  if (f.data[6] == 0 || !sync_ok(f.data[6])) return FrameError::out_of_range;
  for (std::size_t k = 0; k < a.angle.size(); ++k) a.angle[k] = get16(f, 2 * k);
  a.sync = f.data[6];
  return FrameError::none;
}

can::Frame encode_inertial_sample(std::uint8_t node, const InertialSample& s) {
  auto f = frame(cob_id(function::tpdo1, node), 8);
  f.data[0] = static_cast<std::uint8_t>((s.index & 0x0F) | ((s.count - 1) << 4));
  f.data[1] = s.sync;
  for (std::size_t k = 0; k < s.value.size(); ++k)
    put16(f, 2 + 2 * k, static_cast<std::uint16_t>(s.value[k]));
  return f;
}

FrameError decode_inertial_sample(const can::Frame& f, InertialSample& s) {
  if (!shape_ok(f, 8)) return FrameError::bad_length;
  InertialSample out;
  out.index = f.data[0] & 0x0F;
  out.count = static_cast<std::uint8_t>((f.data[0] >> 4) + 1);
  out.sync = f.data[1];
  if (out.index >= out.count || out.sync == 0 || !sync_ok(out.sync)) return FrameError::out_of_range;
  for (std::size_t k = 0; k < out.value.size(); ++k) out.value[k] = gets16(f, 2 + 2 * k);
  s = out;
  return FrameError::none;
}

can::Frame encode_nav_fix(std::uint8_t node, const NavFix& n) {
  auto f = frame(cob_id(function::tpdo1, node), 7);
  put16(f, 0, static_cast<std::uint16_t>(n.x));
  put16(f, 2, static_cast<std::uint16_t>(n.y));
  put16(f, 4, static_cast<std::uint16_t>(n.heading));
  f.data[6] = n.sync;
  return f;
}

FrameError decode_nav_fix(const can::Frame& f, NavFix& n) {
  if (!shape_ok(f, 7)) return FrameError::bad_length;
  if (f.data[6] == 0 || !sync_ok(f.data[6])) return FrameError::out_of_range;
  n = {gets16(f, 0), gets16(f, 2), gets16(f, 4), f.data[6]};
  return FrameError::none;
}

int worst_case_bits(std::uint8_t dlc, bool extended) {
  // SOF 1, ID 11, RTR 1, IDE 1, r0 1, DLC 4, CRC 15; the 29-bit form adds SRR and 18 ID bits.
  const int stuffed = (extended ? 54 : 34) + 8 * dlc;
  const int unstuffed = 1 + 2 + 7 + 3;  // CRC delimiter, ACK slot and delimiter, EOF, intermission
  return stuffed + (stuffed - 1) / 4 + unstuffed;
}

std::optional<std::string> describe(const can::Frame& f, const NodeIds& nodes) {
  if (f.extended || f.error || f.remote) return std::nullopt;
  const std::uint32_t code = f.id & function::mask;
  const auto node = static_cast<std::uint8_t>(f.id & node_mask);
  const std::pair<std::uint8_t, const char*> names[] = {{nodes.counters, "CTR"},
                                                        {nodes.dacs, "DAC"},
                                                        {nodes.resolvers, "RES"},
                                                        {nodes.inertial, "IMU"},
                                                        {nodes.navigation, "NAV"}};
  if (f.id == function::sync) {
    std::uint8_t c = 0;
    if (decode_sync(f, c) != FrameError::none) return std::nullopt;
    return fmt::format("SYNC SYNC_COUNTER={}", c);
  }
  const char* who = nullptr;
  for (const auto& [id, name] : names)
    if (id == node) who = name;
  if (who == nullptr) return std::nullopt;
  const std::string_view w = who;
  if (code == function::heartbeat) {
    NodeState s{};
    if (decode_heartbeat(f, s) != FrameError::none) return std::nullopt;
    return fmt::format("HEARTBEAT_{} NODE_STATE={}", w, static_cast<int>(s));
  }
  if (code == function::emergency) {
    Emergency e;
    if (decode_emergency(f, e) != FrameError::none) return std::nullopt;
    return fmt::format("EMCY_{} ERROR_CODE={} ERROR_REGISTER={}", w, e.code, e.error_register);
  }
  if (w == "CTR" && code == function::rpdo1) {
    CounterLoad l;
    if (decode_counter_load(f, l) != FrameError::none) return std::nullopt;
    std::string s = "CTR_LOAD";
    const char* tag[] = {"A", "B"};
    for (std::size_t k = 0; k < l.size; ++k)
      s += fmt::format(" CH_{0}={1} COUNT_{0}={2}", tag[k], l.records[k].channel, l.records[k].count);
    return s;
  }
  if (w == "CTR" && code == function::rpdo2) {
    Control c{};
    if (decode_control(f, c) != FrameError::none) return std::nullopt;
    return fmt::format("CTR_CONTROL COMMAND={}", static_cast<int>(c));
  }
  if (w == "CTR" && code == function::tpdo1) {
    CounterStatus s;
    if (decode_counter_status(f, s) != FrameError::none) return std::nullopt;
    return fmt::format("CTR_STATUS ON_MASK={} ACCEPTED={} SYNC_COUNTER={}", s.on_mask, s.accepted,
                       s.sync);
  }
  if (w == "CTR" && code == function::tpdo2) {
    CounterReadback r;
    if (decode_counter_readback(f, r) != FrameError::none) return std::nullopt;
    std::string s = fmt::format("CTR_READBACK FIRST_CHANNEL={}", r.first_channel);
    for (std::size_t k = 0; k < r.size; ++k) s += fmt::format(" COUNT_{}={}", k, r.counts[k]);
    return s;
  }
  if (w == "DAC" && code == function::rpdo1) {
    onboard::DacCounts c{};
    if (decode_dac_set(f, c) != FrameError::none) return std::nullopt;
    return fmt::format("DAC_SET DAC_Z={} DAC_PITCH={} DAC_ROLL={}", c[0], c[1], c[2]);
  }
  if (w == "DAC" && code == function::tpdo1) {
    DacOutput o;
    if (decode_dac_output(f, o) != FrameError::none) return std::nullopt;
    return fmt::format("DAC_OUTPUT DAC_Z={} DAC_PITCH={} DAC_ROLL={} SYNC_COUNTER={}", o.counts[0],
                       o.counts[1], o.counts[2], o.sync);
  }
  if (w == "RES" && code == function::tpdo1) {
    ResolverAngles a;
    if (decode_resolver_angles(f, a) != FrameError::none) return std::nullopt;
    return fmt::format("RES_ANGLE ANGLE_Z={} ANGLE_PITCH={} ANGLE_ROLL={} SYNC_COUNTER={}",
                       a.angle[0], a.angle[1], a.angle[2], a.sync);
  }
  if (w == "IMU" && code == function::tpdo1) {
    InertialSample s;
    if (decode_inertial_sample(f, s) != FrameError::none) return std::nullopt;
    return fmt::format(
        "IMU_SAMPLE SAMPLE_INDEX={} SAMPLE_COUNT_M1={} SYNC_COUNTER={} GYRO={} ACCEL_X={} "
        "ACCEL_Y={}",
        s.index, s.count - 1, s.sync, s.value[0], s.value[1], s.value[2]);
  }
  if (w == "NAV" && code == function::tpdo1) {
    NavFix n;
    if (decode_nav_fix(f, n) != FrameError::none) return std::nullopt;
    return fmt::format("NAV_FIX NAV_X={} NAV_Y={} NAV_HEADING={} SYNC_COUNTER={}", n.x, n.y,
                       n.heading, n.sync);
  }
  return std::nullopt;
}

}  // namespace flatfloor::drivers
