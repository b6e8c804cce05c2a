// libFuzzer: one candidate frame (after deframing or reassembly) into the frame and message decoders
// of both profiles, in every direction.
#include <cstddef>
#include <cstdint>
#include <span>

#include "flatfloor/link/frame.hpp"
#include "flatfloor/link/messages.hpp"
#include "flatfloor/link/receiver.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace flatfloor::link;
  const std::span<const std::uint8_t> bytes(data, size);
  const DecodedFrame decoded = decode_frame(bytes);
  for (Profile profile : {Profile::flatfloor, Profile::report}) {
    const MessageFormat format{Scale{}, profile};
    if (decoded.error == FrameError::none) {
      if (auto message = decode_message(decoded.frame, format)) {
        // A decoded message must encode again (telemetry saturates, commands may be refused).
        Frame again;
        (void)encode_message(*message, format, again);
      }
    }
    for (Direction d : {Direction::uplink, Direction::downlink, Direction::both}) {
      Receiver receiver(format, d);
      (void)receiver.accept(bytes);
    }
  }
  return 0;
}
