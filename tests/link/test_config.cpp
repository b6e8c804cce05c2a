// config/link.toml: the checked-in file holds the built-in defaults, and bad input names the file,
// line, field and what was expected.

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "flatfloor/link/config.hpp"

namespace flatfloor::link {
namespace {

using namespace std::chrono_literals;

std::filesystem::path write_config(const std::string& name, const std::string& text) {
  const auto path = std::filesystem::temp_directory_path() /
                    ("flatfloor-link-" + std::to_string(getpid()) + "-" + name + ".toml");
  std::ofstream(path) << text;
  return path;
}

std::string error_of(const std::string& text) {
  const auto path = write_config("bad", text);
  try {
    load_link_config(path);
  } catch (const ConfigError& e) {
    std::filesystem::remove(path);
    return e.what();
  }
  std::filesystem::remove(path);
  return "no error";
}

TEST(LinkConfig, CheckedInFileIsTheDefaults) {
  const LinkConfig c = load_link_config(FLATFLOOR_SOURCE_DIR "/config/link.toml");
  const LinkConfig d;
  EXPECT_EQ(c.format.scale, (Scale{1000, 10000}));
  EXPECT_EQ(c.format.profile, Profile::flatfloor);
  EXPECT_EQ(c.major_cycle_ms, 100);
  EXPECT_EQ(c.mode, CommandMode::position);
  EXPECT_EQ(c.serial.device, d.serial.device);
  EXPECT_EQ(c.serial.baud, 115200);
  EXPECT_EQ(c.reconnect_interval, 500ms);
  EXPECT_EQ(c.can.uplink_id, 0x100U);
  EXPECT_EQ(c.can.downlink_id, 0x101U);
  EXPECT_EQ(c.can.n_bs, 1000ms);
  EXPECT_EQ(c.emulator.uplink.delay, d.emulator.uplink.delay);
  EXPECT_EQ(c.emulator.uplink.jitter, d.emulator.uplink.jitter);
  EXPECT_EQ(c.emulator.uplink.rate_bps, 10e3);
  EXPECT_EQ(c.emulator.downlink.rate_bps, 1e6);
  EXPECT_EQ(c.emulator.uplink.reorder_delay, 150ms);
  EXPECT_EQ(c.emulator.seed, 1U);
}

TEST(LinkConfig, EmptyFileGivesTheDefaultsToo) {
  const auto path = write_config("empty", "");
  const LinkConfig c = load_link_config(path);
  EXPECT_EQ(c.format.scale, (Scale{1000, 10000}));
  EXPECT_EQ(c.emulator.downlink.rate_bps, 1e6);
  std::filesystem::remove(path);
}

TEST(LinkConfig, ValuesAreRead) {
  const auto path = write_config("values", R"(
[link]
ul = 500
profile = "report"
major_cycle = 0.05
command_mode = "rate"
[serial]
parity = "odd"
stop_bits = 2
[can]
extended = true
uplink_id = 0x18FF0001
[emulator.uplink]
loss = 0.25
)");
  const LinkConfig c = load_link_config(path);
  EXPECT_EQ(c.format.scale.ul, 500);
  EXPECT_EQ(c.format.profile, Profile::report);
  EXPECT_EQ(c.major_cycle_ms, 50);
  EXPECT_EQ(c.mode, CommandMode::rate);
  EXPECT_EQ(c.serial.parity, Parity::odd);
  EXPECT_EQ(c.serial.stop_bits, 2);
  EXPECT_TRUE(c.can.extended);
  EXPECT_EQ(c.can.uplink_id, 0x18FF0001U);
  EXPECT_EQ(c.emulator.uplink.loss, 0.25);
  const Hello h = c.hello(Role::tom_b);
  EXPECT_EQ(h.role, Role::tom_b);
  EXPECT_EQ(h.scale.ul, 500);
  EXPECT_EQ(h.profile, Profile::report);
  EXPECT_EQ(c.isotp(Role::mainframe).tx_id, 0x18FF0001U);
  EXPECT_EQ(c.isotp(Role::tom_b).rx_id, 0x18FF0001U);
  EXPECT_EQ(c.isotp(Role::tom_b).tx_id, 0x101U);
  std::filesystem::remove(path);
}

TEST(LinkConfig, ErrorsNameFileLineFieldAndExpectation) {
  EXPECT_NE(error_of("[link]\nul = 0\n").find(":2: link.ul: expected words per metre, 1..65535"),
            std::string::npos);
  EXPECT_NE(error_of("[link]\n\nua = \"x\"\n").find(":3: link.ua: expected"), std::string::npos);
  EXPECT_NE(error_of("[link]\nprofile = \"nasa\"\n").find("\"flatfloor\" or \"report\""),
            std::string::npos);
  EXPECT_NE(error_of("[can]\nuplink_id = 0x800\n").find("can.uplink_id: expected an 11-bit"),
            std::string::npos);
  EXPECT_NE(error_of("[can]\nuplink_id = 0x101\n").find("other than can.uplink_id"),
            std::string::npos);
  EXPECT_NE(error_of("[emulator.uplink]\nloss = 1.5\n").find("emulator.uplink.loss: expected a "
                                                             "probability"),
            std::string::npos);
  EXPECT_NE(error_of("[serial]\nbaud = 12345\n").find("serial.baud = 12345"), std::string::npos);
  EXPECT_NE(error_of("[serial]\nspeed = 9600\n").find(":2: serial.speed: unknown key"),
            std::string::npos);
  EXPECT_NE(error_of("[can]\nextended = 1\n").find("expected true or false"), std::string::npos);
  EXPECT_NE(error_of("[link\n").find(":1:"), std::string::npos) << "a TOML syntax error";
  EXPECT_NE(error_of("[serial]\ndevice = \"\"\n").find("serial.device: expected a device path"),
            std::string::npos);
}

TEST(LinkConfig, MissingFileIsAnError) {
  EXPECT_THROW(load_link_config("/nonexistent/link.toml"), ConfigError);
}

}  // namespace
}  // namespace flatfloor::link
