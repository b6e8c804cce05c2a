#pragma once
// The link's configuration file (config/link.toml documents every field). Every key is optional
// and defaults to the value listed there; an unknown key or a value out of range is an error that
// names the file, line, field and what was expected.

#include <chrono>
#include <cstdint>
#include <filesystem>
#include <stdexcept>
#include <string>

#include "flatfloor/link/emulator.hpp"
#include "flatfloor/link/isotp.hpp"
#include "flatfloor/link/messages.hpp"
#include "flatfloor/link/serial_port.hpp"

namespace flatfloor::link {

struct CanLinkConfig {
  std::string interface = "vcan0";
  std::uint32_t uplink_id = 0x100;    // mainframe -> TOM-B data, and flow control for the downlink
  std::uint32_t downlink_id = 0x101;  // TOM-B -> mainframe data, and flow control for the uplink
  bool extended = false;
  std::uint8_t block_size = 0;
  std::uint8_t st_min = 0;
  std::chrono::milliseconds n_bs{1000};
  std::chrono::milliseconds n_cr{1000};
  std::chrono::milliseconds n_as{1000};
  std::uint8_t n_wft_max = 10;
};

struct LinkConfig {
  MessageFormat format;
  std::uint16_t major_cycle_ms = 100;
  CommandMode mode = CommandMode::position;
  SerialConfig serial{"/dev/ttyS0"};
  std::chrono::milliseconds reconnect_interval{500};
  CanLinkConfig can;
  EmulatorConfig emulator;

  Hello hello(Role role) const;
  // The mainframe sends on the uplink identifier, TOM-B on the downlink one.
  IsoTpConfig isotp(Role role) const;
};

class ConfigError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

LinkConfig load_link_config(const std::filesystem::path& path);

}  // namespace flatfloor::link
