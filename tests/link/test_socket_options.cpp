// Which SocketCAN options the bus can do without (socket_options.hpp), decided against a
// stand-in setsockopt: runs on a host without kernel CAN. The real thing, the aarch64 build's
// test_socketcan under qemu-aarch64 (which lacks four of them), runs in the vcan rig.
#include <gtest/gtest.h>
#include <linux/can/raw.h>

#include <cerrno>
#include <map>
#include <string>
#include <system_error>
#include <utility>
#include <vector>

#include "flatfloor/can/socket_options.hpp"

namespace flatfloor::can {
namespace {

// A kernel that answers `refused[{level, name}]` (an errno) and 0 for every other option, and
// remembers what was asked.
struct Kernel {
  std::map<std::pair<int, int>, int> refused;
  std::vector<std::pair<int, int>> asked;
  SetOption setter() {
    return [this](int level, int name, const void*, socklen_t) {
      asked.emplace_back(level, name);
      const auto it = refused.find({level, name});
      return it == refused.end() ? 0 : it->second;
    };
  }
};

TEST(SocketOptions, AFullKernelHasEverything) {
  Kernel k;
  const auto r = set_receive_options(k.setter(), "can0");
  EXPECT_TRUE(r.drops_counted);
  EXPECT_EQ(r.time, ReceiveTime::nanoseconds);
  EXPECT_TRUE(r.missing.empty());
  const std::vector<std::pair<int, int>> asked = {{SOL_SOCKET, SO_RXQ_OVFL},
                                                  {SOL_SOCKET, SO_TIMESTAMPNS}};
  EXPECT_EQ(k.asked, asked) << "SO_TIMESTAMP only when SO_TIMESTAMPNS is missing";
}

// qemu-user 7.2's answers: ENOPROTOOPT for SO_RXQ_OVFL and SO_TIMESTAMPNS, SO_TIMESTAMP passed.
TEST(SocketOptions, AnEmulatorWithoutTheDropCounterAndNanosecondsStillOpens) {
  Kernel k;
  k.refused = {{{SOL_SOCKET, SO_RXQ_OVFL}, ENOPROTOOPT}, {{SOL_SOCKET, SO_TIMESTAMPNS}, ENOPROTOOPT}};
  const auto r = set_receive_options(k.setter(), "vcan0");
  EXPECT_FALSE(r.drops_counted);
  EXPECT_EQ(r.time, ReceiveTime::microseconds);
  ASSERT_EQ(r.missing.size(), 2U);
  EXPECT_EQ(r.missing[0].option, "SO_RXQ_OVFL");
  EXPECT_EQ(r.missing[0].reason, "Protocol not available");
  EXPECT_EQ(describe(r.missing[0], "vcan0"),
            "SocketCAN vcan0: SO_RXQ_OVFL not available (Protocol not available): frames lost in "
            "the receive queue are not counted (rx_dropped stays 0); a lost answer still shows as "
            "an incomplete cycle, a lost heartbeat as the node lost");
  EXPECT_EQ(r.missing[1].option, "SO_TIMESTAMPNS");
  EXPECT_NE(r.missing[1].cost.find("microseconds"), std::string::npos) << r.missing[1].cost;
}

TEST(SocketOptions, WithoutAnyTimestampFramesCarryNone) {
  Kernel k;
  k.refused = {{{SOL_SOCKET, SO_TIMESTAMPNS}, EOPNOTSUPP}, {{SOL_SOCKET, SO_TIMESTAMP}, ENOPROTOOPT}};
  const auto r = set_receive_options(k.setter(), "can0");
  EXPECT_TRUE(r.drops_counted);
  EXPECT_EQ(r.time, ReceiveTime::none);
  ASSERT_EQ(r.missing.size(), 2U);
  EXPECT_EQ(r.missing[1].option, "SO_TIMESTAMP");
}

// Only "no such option" is survivable: a refusal of the socket itself (a bad descriptor, no
// memory, no permission) means the bus is not what it should be, and it does not open.
TEST(SocketOptions, AnyOtherRefusalStillStopsTheBus) {
  for (const int error : {EBADF, ENOMEM, EPERM, EINVAL}) {
    Kernel k;
    k.refused = {{{SOL_SOCKET, SO_RXQ_OVFL}, error}};
    try {
      set_receive_options(k.setter(), "can0");
      ADD_FAILURE() << "opened after errno " << error;
    } catch (const std::system_error& e) {
      EXPECT_EQ(e.code().value(), error);
      EXPECT_NE(std::string(e.what()).find("SocketCAN can0: setsockopt(SO_RXQ_OVFL)"),
                std::string::npos)
          << e.what();
    }
  }
}

TEST(SocketOptions, FiltersAndErrorMaskAreOptionalToo) {
  Kernel k;
  k.refused = {{{SOL_CAN_RAW, CAN_RAW_FILTER}, ENOPROTOOPT}};
  const int value = 0;
  const auto filter = set_optional(k.setter(), SOL_CAN_RAW, CAN_RAW_FILTER, &value, sizeof value,
                                   "CAN_RAW_FILTER", "filtered in the program", "vcan0");
  ASSERT_TRUE(filter);
  EXPECT_EQ(filter->option, "CAN_RAW_FILTER");
  EXPECT_EQ(filter->cost, "filtered in the program");
  EXPECT_FALSE(set_optional(k.setter(), SOL_CAN_RAW, CAN_RAW_ERR_FILTER, &value, sizeof value,
                            "CAN_RAW_ERR_FILTER", "no error frames", "vcan0"));
  EXPECT_TRUE(option_unknown(ENOPROTOOPT));
  EXPECT_FALSE(option_unknown(ENODEV));
}

}  // namespace
}  // namespace flatfloor::can
