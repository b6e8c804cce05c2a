#include "flatfloor/can/error_frame.hpp"

#include <algorithm>

namespace flatfloor::can {
namespace {

// data[1] of a controller-class error frame (CAN_ERR_CRTL_*).
constexpr std::uint8_t crtl_rx_overflow = 0x01;
constexpr std::uint8_t crtl_tx_overflow = 0x02;
constexpr std::uint8_t crtl_rx_warning = 0x04;
constexpr std::uint8_t crtl_tx_warning = 0x08;
constexpr std::uint8_t crtl_rx_passive = 0x10;
constexpr std::uint8_t crtl_tx_passive = 0x20;

BusState controller_state(std::uint8_t status) {
  if ((status & (crtl_rx_passive | crtl_tx_passive)) != 0) return BusState::passive;
  if ((status & (crtl_rx_warning | crtl_tx_warning)) != 0) return BusState::warning;
  return BusState::active;
}

}  // namespace

std::optional<ErrorReport> decode_error(const Frame& frame) {
  if (!frame.error) return std::nullopt;
  ErrorReport report;
  report.classes = frame.id & error_class::all;
  if ((report.classes & error_class::controller) != 0) {
    report.state = controller_state(frame.data[1]);
    report.controller_overflow = (frame.data[1] & (crtl_rx_overflow | crtl_tx_overflow)) != 0;
  }
  if ((report.classes & error_class::bus_off) != 0) report.state = BusState::bus_off;
  report.restarted = (report.classes & error_class::restarted) != 0;
  if ((report.classes & error_class::counters) != 0) {
    report.tx_errors = frame.data[6];
    report.rx_errors = frame.data[7];
    // The counters themselves set the state (ISO 11898-1: 96 warning, 128 passive) when the
    // controller's status byte is silent about it.
    const std::uint8_t worst = std::max(frame.data[6], frame.data[7]);
    if (report.state == BusState::active && worst >= 128) report.state = BusState::passive;
    if (report.state == BusState::active && worst >= 96) report.state = BusState::warning;
  }
  return report;
}

}  // namespace flatfloor::can
