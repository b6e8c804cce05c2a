// The userspace CAN bus on real loopback multicast sockets: every kind of classic frame crosses
// intact, an endpoint never hears itself, SocketCAN's filter rule, every endpoint hears every
// other, and a datagram that is not a frame is counted and dropped. Waits are bounded waits on
// the sockets; a "nothing arrives" check follows a frame that a witness endpoint already received.

#include <gtest/gtest.h>

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <memory>
#include <set>
#include <stdexcept>
#include <system_error>
#include <vector>

#include "endpoints.hpp"
#include "flatfloor/can/open_bus.hpp"
#include "flatfloor/can/udp_bus.hpp"

namespace flatfloor::can {
namespace {

using namespace std::chrono_literals;
using testing::Address;
using testing::fresh_address;

constexpr auto patience = 5s;

Frame make(std::uint32_t id, std::uint8_t dlc, bool extended = false, bool remote = false) {
  Frame f;
  f.id = id;
  f.dlc = dlc;
  f.extended = extended;
  f.remote = remote;
  for (std::uint8_t i = 0; i < dlc; ++i) f.data[i] = static_cast<std::uint8_t>(0xA0 + i + dlc);
  return f;
}

Frame next(UdpMulticastBus& bus) {
  if (!bus.wait_readable(patience)) throw std::runtime_error("no frame within 5 s");
  auto f = bus.receive();
  if (!f) throw std::runtime_error("wait_readable said ready, receive had nothing");
  return *f;
}

struct Pair : ::testing::Test {
  Address address = fresh_address();
  UdpMulticastBus a{address.group, address.port};
  UdpMulticastBus b{address.group, address.port};
};

TEST_F(Pair, EveryKindOfClassicFrameCrossesIntact) {
  std::vector<Frame> sent;
  for (std::uint8_t dlc = 0; dlc <= 8; ++dlc) sent.push_back(make(0x123, dlc));
  for (std::uint8_t dlc = 0; dlc <= 8; ++dlc) sent.push_back(make(0x1ABCDEF0, dlc, true));
  sent.push_back(make(0x7FF, 0, false, true));   // remote, standard
  sent.push_back(make(0x1FFFFFFF, 4, true, true));  // remote, extended, with a length
  sent.push_back(make(0x000, 8));
  for (const Frame& f : sent) ASSERT_EQ(a.send(f), SendStatus::sent);
  for (const Frame& f : sent) {
    const Frame got = next(b);
    EXPECT_EQ(got, f);
    EXPECT_EQ(got.extended, f.extended);
    EXPECT_EQ(got.remote, f.remote);
    EXPECT_GT(got.timestamp.count(), 0) << "stamped by the kernel on receipt";
  }
  EXPECT_EQ(a.counters().sent, sent.size());
  EXPECT_EQ(b.counters().received, sent.size());
  EXPECT_EQ(b.malformed(), 0U);
}

TEST_F(Pair, AnEndpointDoesNotReceiveItsOwnFrames) {
  ASSERT_NE(a.sender_id(), b.sender_id());
  const Frame mine = make(0x100, 2);
  ASSERT_EQ(a.send(mine), SendStatus::sent);
  EXPECT_EQ(next(b), mine);
  // Its looped-back copy reached a before b's reply was even sent; a must skip it.
  const Frame reply = make(0x101, 3);
  ASSERT_EQ(b.send(reply), SendStatus::sent);
  EXPECT_EQ(next(a), reply);
  EXPECT_FALSE(a.receive()) << "nothing else: the own frame was dropped, not queued";
  EXPECT_EQ(a.counters().received, 1U);
  EXPECT_EQ(a.malformed(), 0U) << "an own frame is not malformed";
}

TEST_F(Pair, FiltersFollowSocketCansRule) {
  // 11-bit data frames with identifier 0x100 only: EFF and RTR are in the mask.
  const Filter only = {0x100, eff_flag | rtr_flag | sff_mask};
  b.set_filters(std::span<const Filter>(&only, 1));
  ASSERT_EQ(a.send(make(0x200, 1)), SendStatus::sent);
  ASSERT_EQ(a.send(make(0x100, 1, true)), SendStatus::sent);
  ASSERT_EQ(a.send(make(0x100, 1, false, true)), SendStatus::sent);
  ASSERT_EQ(a.send(make(0x100, 5)), SendStatus::sent);
  EXPECT_EQ(next(b), make(0x100, 5)) << "the three before it were filtered out";
  EXPECT_FALSE(b.receive());

  // An inverted filter: everything but 0x100.
  const Filter all_but = {0x100 | inv_filter, sff_mask};
  b.set_filters(std::span<const Filter>(&all_but, 1));
  ASSERT_EQ(a.send(make(0x100, 1)), SendStatus::sent);
  ASSERT_EQ(a.send(make(0x101, 1)), SendStatus::sent);
  EXPECT_EQ(next(b), make(0x101, 1));
}

TEST(UdpBus, AnEmptyFilterListReceivesNothing) {
  const Address address = fresh_address();
  UdpMulticastBus sender(address.group, address.port);
  UdpMulticastBus deaf(address.group, address.port);
  UdpMulticastBus witness(address.group, address.port);
  deaf.set_filters({});
  for (std::uint8_t i = 0; i < 5; ++i) ASSERT_EQ(sender.send(make(i, 1)), SendStatus::sent);
  for (std::uint8_t i = 0; i < 5; ++i) EXPECT_EQ(next(witness), make(i, 1));
  // The witness has every frame, so the deaf endpoint's copies are in its queue by now.
  EXPECT_FALSE(deaf.wait_readable(100ms));
  EXPECT_FALSE(deaf.receive());
  EXPECT_EQ(deaf.counters().received, 0U);
}

TEST(UdpBus, EveryEndpointHearsEveryOther) {
  const Address address = fresh_address();
  std::vector<std::unique_ptr<UdpMulticastBus>> buses;
  for (int i = 0; i < 4; ++i) buses.push_back(std::make_unique<UdpMulticastBus>(address.group, address.port));
  for (std::size_t i = 0; i < buses.size(); ++i) {
    ASSERT_EQ(buses[i]->send(make(static_cast<std::uint32_t>(0x10 + i), 1)), SendStatus::sent);
  }
  for (std::size_t i = 0; i < buses.size(); ++i) {
    std::set<std::uint32_t> heard;
    for (std::size_t k = 0; k + 1 < buses.size(); ++k) heard.insert(next(*buses[i]).id);
    std::set<std::uint32_t> others;
    for (std::size_t j = 0; j < buses.size(); ++j)
      if (j != i) others.insert(static_cast<std::uint32_t>(0x10 + j));
    EXPECT_EQ(heard, others) << "endpoint " << i;
  }
}

TEST(UdpBus, BusesOnOtherGroupsOrPortsDoNotMeet) {
  const Address one = fresh_address();
  const Address two = fresh_address();  // same group, next port
  const Address three{"239.255.254.254", one.port};  // same port, another group
  UdpMulticastBus a(one.group, one.port);
  UdpMulticastBus b(two.group, two.port);
  UdpMulticastBus c(three.group, three.port);
  UdpMulticastBus witness(one.group, one.port);
  ASSERT_EQ(a.send(make(0x42, 1)), SendStatus::sent);
  EXPECT_EQ(next(witness), make(0x42, 1));
  EXPECT_FALSE(b.wait_readable(100ms));
  EXPECT_FALSE(c.wait_readable(100ms));
}

// A plain UDP socket that sends raw datagrams to the bus's group.
class Injector {
 public:
  explicit Injector(const Address& address) : fd_(socket(AF_INET, SOCK_DGRAM, 0)) {
    if (fd_ < 0) throw std::system_error(errno, std::generic_category(), "socket");
    in_addr loopback{};
    loopback.s_addr = htonl(INADDR_LOOPBACK);
    setsockopt(fd_, IPPROTO_IP, IP_MULTICAST_IF, &loopback, sizeof loopback);
    to_.sin_family = AF_INET;
    to_.sin_port = htons(address.port);
    inet_pton(AF_INET, address.group.c_str(), &to_.sin_addr);
  }
  ~Injector() { close(fd_); }
  void send(const std::vector<std::uint8_t>& bytes) {
    const ssize_t n = sendto(fd_, bytes.data(), bytes.size(), 0,
                             reinterpret_cast<const sockaddr*>(&to_), sizeof to_);
    ASSERT_EQ(n, static_cast<ssize_t>(bytes.size()));
  }

 private:
  int fd_;
  sockaddr_in to_{};
};

std::vector<std::uint8_t> bytes_of(const UdpDatagram& d) { return {d.begin(), d.end()}; }

TEST_F(Pair, TheDatagramLayoutIsTheDocumentedOne) {
  // docs/udp-bus.md: "FFCB", version, dlc, two zero bytes, sender id and can_id big-endian, data.
  const UdpDatagram d = encode_datagram(make(0x1ABCDEF0, 2, true), 0x0102030405060708ULL);
  const std::vector<std::uint8_t> expected = {'F', 'F', 'C', 'B', 1, 2, 0, 0,
                                              1, 2, 3, 4, 5, 6, 7, 8,
                                              0x9A, 0xBC, 0xDE, 0xF0,
                                              0xA2, 0xA3, 0, 0, 0, 0, 0, 0};
  EXPECT_EQ(bytes_of(d), expected);
  EXPECT_EQ(encode_datagram(make(0x7FF, 0, false, true), 0)[16], 0x40) << "RTR flag";
}

TEST_F(Pair, DatagramsThatAreNotFramesAreCountedAndDropped) {
  Injector injector(address);
  const Frame good = make(0x321, 3);
  const auto valid = bytes_of(encode_datagram(good, a.sender_id() + 1000));
  std::vector<std::vector<std::uint8_t>> bad;
  bad.push_back({valid.begin(), valid.end() - 1});  // short
  auto longer = valid;
  longer.push_back(0);
  bad.push_back(longer);
  bad.push_back({});  // empty
  const auto damaged = [&](std::size_t at, std::uint8_t value) {
    auto copy = valid;
    copy[at] = value;
    bad.push_back(copy);
  };
  damaged(0, 'X');   // magic
  damaged(4, 2);     // version
  damaged(5, 9);     // dlc
  damaged(6, 1);     // reserved
  damaged(16, 0x20);  // the error flag: no error frames on this bus
  damaged(18, 0x08);  // an 11-bit identifier with bit 11 set
  for (const auto& d : bad) injector.send(d);
  injector.send(valid);
  EXPECT_EQ(next(b), good);
  EXPECT_EQ(b.malformed(), bad.size());
  EXPECT_EQ(b.counters().received, 1U);
  EXPECT_EQ(next(a), good) << "every endpoint judges for itself";
  EXPECT_EQ(a.malformed(), bad.size());
}

TEST_F(Pair, InvalidFramesAreRefusedNotCut) {
  EXPECT_EQ(a.send(make(0x123, 9)), SendStatus::error);
  EXPECT_EQ(a.send(make(0x800, 1)), SendStatus::error) << "beyond 11 bits";
  EXPECT_EQ(a.send(make(0x20000000, 1, true)), SendStatus::error) << "beyond 29 bits";
  Frame error = make(0x4, 8);
  error.error = true;
  EXPECT_EQ(a.send(error), SendStatus::error) << "no error frames on this bus";
  EXPECT_EQ(a.counters().sent, 0U);
  a.set_error_mask(0x1FFFFFFF);  // accepted, and harmless
  ASSERT_EQ(a.send(make(0x123, 8)), SendStatus::sent);
  EXPECT_EQ(next(b), make(0x123, 8));
}

TEST_F(Pair, AFullReceiveBufferCountsItsDrops) {
  const int small = 4096;  // the kernel doubles it: a few dozen datagrams
  ASSERT_EQ(setsockopt(b.fd(), SOL_SOCKET, SO_RCVBUF, &small, sizeof small), 0);
  constexpr std::uint64_t count = 200;  // far beyond the buffer, well within the backlog
  for (std::uint64_t i = 0; i < count; ++i) ASSERT_EQ(a.send(make(0x10, 1)), SendStatus::sent);
  std::uint64_t received = 0;
  while (b.receive()) ++received;
  // The kernel stamps its drop count on the datagrams it queues (SO_RXQ_OVFL), so the drops
  // after the last one queued show with the next one, as on a CAN socket.
  ASSERT_EQ(a.send(make(0x11, 1)), SendStatus::sent);
  EXPECT_EQ(next(b), make(0x11, 1));
  EXPECT_GT(b.counters().rx_dropped, 0U);
  EXPECT_EQ(received + 1 + b.counters().rx_dropped, count + 1);
}

TEST(OpenBus, UdpSpecsMakeTheUserspaceBus) {
  const Address address = fresh_address();
  const auto bus = open_bus(address.spec());
  ASSERT_NE(dynamic_cast<UdpMulticastBus*>(bus.get()), nullptr);
  const auto peer = open_bus(address.spec());
  ASSERT_EQ(bus->send(make(0x55, 1)), SendStatus::sent);
  ASSERT_TRUE(peer->wait_readable(patience));
  EXPECT_EQ(peer->receive(), make(0x55, 1));
}

TEST(OpenBus, BadUdpSpecsNameTheSpecAndWhatWasExpected) {
  for (const std::string spec :
       {"udp:239.255.70.1", "udp:239.255.70.1:", "udp:239.255.70.1:0", "udp:239.255.70.1:65536",
        "udp:239.255.70.1:47x", "udp:239.255.70.1:-5", "udp:10.0.0.1:47001", "udp:127.0.0.1:47001",
        "udp:nonsense:47001", "udp::47001", "udp:"}) {
    try {
      open_bus(spec);
      ADD_FAILURE() << spec << " was accepted";
    } catch (const std::invalid_argument& e) {
      const std::string what = e.what();
      EXPECT_NE(what.find("\"" + spec + "\""), std::string::npos) << what;
      EXPECT_NE(what.find("expected"), std::string::npos) << what;
    }
  }
}

TEST(OpenBus, OtherSpecsAreSocketCanInterfaces) {
  // No such interface (and maybe no kernel CAN at all): SocketCanBus's error, naming it.
  try {
    open_bus("nosuchcan0");
    ADD_FAILURE() << "opened an interface that does not exist";
  } catch (const std::system_error& e) {
    EXPECT_NE(std::string(e.what()).find("SocketCAN nosuchcan0"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace flatfloor::can
