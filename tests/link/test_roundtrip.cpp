// Round-trip property tests: random messages of every type, over the in-memory serial stream, a
// pty pair through the termios transport (both directions), and ISO-TP on the CAN loopback. The
// messages lie on the word grid, so what arrives must equal what was sent, exactly.

#include <gtest/gtest.h>

#include <array>
#include <vector>

#include "flatfloor/can/loopback.hpp"
#include "flatfloor/link/isotp.hpp"
#include "flatfloor/link/receiver.hpp"
#include "flatfloor/link/serial_framing.hpp"
#include "flatfloor/link/serial_port.hpp"
#include "support.hpp"

namespace flatfloor::link {
namespace {

constexpr int messages_per_run = 300;
const MessageFormat format{};

using Bytes = std::vector<std::uint8_t>;

Bytes serial_bytes(const Frame& frame) {
  std::array<std::uint8_t, max_serial_bytes> out{};
  return Bytes(out.begin(), out.begin() + static_cast<long>(encode_serial(frame, out)));
}

Bytes frame_bytes(const Frame& frame) {
  std::array<std::uint8_t, max_frame_bytes> out{};
  return Bytes(out.begin(), out.begin() + static_cast<long>(encode_frame(frame, out)));
}

// Sends messages_per_run random messages of one direction through `carry`, which takes the frame
// and hands every frame it received to the receiver; checks they all arrive unchanged.
template <class Carry>
void round_trip(Direction direction, std::uint64_t seed, Carry&& carry) {
  test::MessageSource source(seed);
  Sender sender(format, 65500);  // the sequence numbers wrap during the run
  Receiver receiver(format, direction);
  std::vector<Message> sent;
  std::vector<Message> received;
  for (int i = 0; i < messages_per_run; ++i) {
    const Message m = source.next(direction);
    Frame frame;
    ASSERT_FALSE(sender.prepare(m, frame));
    sent.push_back(m);
    carry(frame, [&](std::span<const std::uint8_t> bytes) {
      if (auto r = receiver.accept(bytes)) received.push_back(r->message);
    });
  }
  ASSERT_EQ(received.size(), sent.size());
  for (std::size_t i = 0; i < sent.size(); ++i) EXPECT_EQ(received[i], sent[i]) << "message " << i;
  EXPECT_EQ(receiver.counters(), (LinkCounters{messages_per_run, 0, 0, 0, 0, 0, 0}));
}

TEST(RoundTrip, InMemorySerialStream) {
  for (Direction d : {Direction::uplink, Direction::downlink}) {
    SerialDeframer deframer;
    LinkCounters framing;
    round_trip(d, 1, [&](const Frame& frame, auto&& deliver) {
      deframer.feed(serial_bytes(frame), framing, deliver);
    });
    EXPECT_EQ(framing, LinkCounters{});
  }
}

TEST(RoundTrip, PtyPairFromTheTransport) {
  test::PtyPair pty;
  SerialPort port(SerialConfig{pty.slave_name()});
  ASSERT_TRUE(port.reopen()) << port.last_error();
  SerialDeframer deframer;
  LinkCounters framing;
  round_trip(Direction::uplink, 2, [&](const Frame& frame, auto&& deliver) {
    const Bytes bytes = serial_bytes(frame);
    ASSERT_TRUE(port.write(bytes)) << port.last_error();
    const Bytes got = pty.read_until([&](const Bytes& b) { return b.size() >= bytes.size(); });
    deframer.feed(got, framing, deliver);
  });
}

TEST(RoundTrip, PtyPairIntoTheTransport) {
  test::PtyPair pty;
  SerialPort port(SerialConfig{pty.slave_name()});
  ASSERT_TRUE(port.reopen()) << port.last_error();
  SerialDeframer deframer;
  LinkCounters framing;
  round_trip(Direction::downlink, 3, [&](const Frame& frame, auto&& deliver) {
    const Bytes bytes = serial_bytes(frame);
    pty.write_all(bytes);
    std::size_t got = 0;
    std::array<std::uint8_t, 256> buffer{};
    while (got < bytes.size()) {
      ASSERT_TRUE(port.wait_readable(5000)) << "no bytes within 5 s";
      const std::size_t n = port.read(buffer);
      ASSERT_TRUE(port.up()) << port.last_error();
      deframer.feed(std::span<const std::uint8_t>(buffer.data(), n), framing, deliver);
      got += n;
    }
  });
}

TEST(RoundTrip, IsoTpOnTheCanLoopback) {
  can::LoopbackBus bus([] { return std::chrono::nanoseconds(0); });
  IsoTpChannel mainframe(bus.open(), IsoTpConfig{0x100, 0x101});
  IsoTpChannel tom_b(bus.open(), IsoTpConfig{0x101, 0x100});
  const IsoTpClock::time_point now{};
  for (Direction d : {Direction::uplink, Direction::downlink}) {
    IsoTpChannel& from = d == Direction::uplink ? mainframe : tom_b;
    IsoTpChannel& to = d == Direction::uplink ? tom_b : mainframe;
    round_trip(d, 4, [&](const Frame& frame, auto&& deliver) {
      ASSERT_TRUE(from.send(frame_bytes(frame), now));
      for (int i = 0; i < 8 && from.sending(); ++i) {
        to.poll(now, deliver);
        from.poll(now, [](std::span<const std::uint8_t>) {});
      }
      to.poll(now, deliver);
      ASSERT_FALSE(from.sending());
    });
  }
  EXPECT_EQ(mainframe.counters().sent, static_cast<std::uint64_t>(messages_per_run));
  EXPECT_EQ(tom_b.counters().received, static_cast<std::uint64_t>(messages_per_run));
}

}  // namespace
}  // namespace flatfloor::link
