#include "flatfloor/link/session.hpp"

namespace flatfloor::link {
namespace {

MessageFormat format_of(const Hello& h) { return MessageFormat{h.scale, h.profile}; }

}  // namespace

Session::Session(Hello local)
    : local_(local),
      sender_(format_of(local)),
      receiver_(format_of(local),
                local.role == Role::mainframe ? Direction::downlink : Direction::uplink) {}

Frame Session::hello() {
  hello_owed_ = false;
  message_since_hello_ = false;
  Frame frame;
  // A hello always encodes: it has no value that can be out of range.
  sender_.prepare(local_, frame);
  return frame;
}

std::optional<FieldError> Session::prepare(const Message& message, Frame& out) {
  if (state_ != State::running) {
    return FieldError{state_ == State::refused
                          ? "the link refused to run: " + refusal_
                          : std::string("the link is not running yet: no hello from the peer")};
  }
  return sender_.prepare(message, out);
}

std::optional<Message> Session::accept(std::span<const std::uint8_t> bytes) {
  auto received = receiver_.accept(bytes);
  if (!received || state_ == State::refused) return std::nullopt;
  if (const auto* peer = std::get_if<Hello>(&received->message)) {
    hello_owed_ = !message_since_hello_;
    if (auto mismatch = hello_mismatch(local_, *peer)) {
      state_ = State::refused;
      refusal_ = *mismatch;
    } else {
      state_ = State::running;
    }
    return std::nullopt;
  }
  if (state_ != State::running) {
    // The frame checks counted it accepted; before the hello it is a reject instead, so that every
    // frame still lands in exactly one counter.
    ++receiver_.counters().reject;
    --receiver_.counters().accepted;
    return std::nullopt;
  }
  message_since_hello_ = true;
  hello_owed_ = false;
  return received->message;
}

}  // namespace flatfloor::link
