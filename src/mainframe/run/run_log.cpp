#include "run_log.hpp"

#include <array>

namespace flatfloor::mainframe {
namespace {

// seq and type as the block's header words say, before any check (the bytes tell the rest);
// -1 for a block too short to have a header.
std::array<double, 2> header_of(std::span<const std::uint8_t> bytes) {
  if (bytes.size() < 2 * link::header_words) return {-1.0, -1.0};
  return {static_cast<double>((bytes[2] << 8) | bytes[3]), static_cast<double>(bytes[0])};
}

const std::vector<log::Column> frame_columns = {{"seq", ""}, {"type", ""}};

}  // namespace

RunLog::RunLog(const std::string& path, CommandMode mode, bool omm) {
  if (path.empty()) return;
  writer_ = std::make_unique<log::Writer>(path, "flatfloor-mainframe");
  const bool rate = mode == CommandMode::rate;
  const std::string angle = rate ? "rad/s" : "rad";
  const std::string length = rate ? "m/s" : "m";
  command_ = writer_->declare({"mainframe.command",
                               {{"yaw", angle},
                                {"x", length},
                                {"y", length},
                                {"z", length},
                                {"pitch", angle},
                                {"roll", angle},
                                {"mode", ""}}});
  telemetry_ = writer_->declare({"mainframe.telemetry",
                                 {{"yaw", "rad"},
                                  {"x", "m"},
                                  {"y", "m"},
                                  {"z", "m"},
                                  {"pitch", "rad"},
                                  {"roll", "rad"},
                                  {"flag", ""},
                                  {"major_cycle", "count"},
                                  {"overruns", "count"},
                                  {"hold", ""},
                                  {"limited", ""}}});
  tx_ = writer_->declare({"mainframe.link_tx", frame_columns, true});
  rx_ = writer_->declare({"mainframe.link_rx", frame_columns, true});
  if (omm) {
    // S(1..14), report §2.4: position, velocity (LVF), angular momentum (LVF), quaternion, mass.
    state_ = writer_->declare({"mainframe.state",
                               {{"s1", "m"},
                                {"s2", "m"},
                                {"s3", "m"},
                                {"s4", "m/s"},
                                {"s5", "m/s"},
                                {"s6", "m/s"},
                                {"s7", "kg m^2/s"},
                                {"s8", "kg m^2/s"},
                                {"s9", "kg m^2/s"},
                                {"s10", ""},
                                {"s11", ""},
                                {"s12", ""},
                                {"s13", ""},
                                {"s14", "kg"}}});
  }
}

void RunLog::command(std::int64_t t_ns, const Command& c) {
  if (!writer_) return;
  const std::array<double, 7> v = {c.yaw,   c.x,    c.y, c.z,
                                   c.pitch, c.roll, static_cast<double>(static_cast<int>(c.mode))};
  writer_->write(command_, t_ns, v);
}

void RunLog::telemetry(std::int64_t t_ns, const link::Telemetry& t) {
  if (!writer_) return;
  const std::array<double, 11> v = {t.yaw,
                                    t.x,
                                    t.y,
                                    t.z,
                                    t.pitch,
                                    t.roll,
                                    static_cast<double>(static_cast<int>(t.flag)),
                                    static_cast<double>(t.major_cycle),
                                    static_cast<double>(t.overruns),
                                    static_cast<double>(static_cast<int>(t.hold)),
                                    static_cast<double>(t.limited)};
  writer_->write(telemetry_, t_ns, v);
}

void RunLog::state(std::int64_t t_ns, const StateVector& state) {
  if (!writer_) return;
  writer_->write(state_, t_ns, state.to_array());
}

void RunLog::sent(std::int64_t t_ns, const link::Frame& frame) {
  if (!writer_) return;
  std::array<std::uint8_t, link::max_frame_bytes> bytes{};
  const std::size_t n = link::encode_frame(frame, bytes);
  writer_->write(tx_, t_ns, std::array<double, 2>{static_cast<double>(frame.seq),
                                                  static_cast<double>(frame.type)},
                 std::span<const std::uint8_t>(bytes.data(), n));
}

void RunLog::received(std::int64_t t_ns, std::span<const std::uint8_t> block) {
  if (!writer_) return;
  writer_->write(rx_, t_ns, header_of(block), block);
}

void RunLog::flush() {
  if (writer_) writer_->flush();
}

}  // namespace flatfloor::mainframe
