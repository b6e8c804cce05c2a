#pragma once
// One end of the link with its start-up check: each end sends its hello; nothing else is sent or
// accepted until the peer's hello has arrived and agrees (protocol version, UL, UA, major cycle,
// command mode, profile, and opposite roles). A disagreement refuses to run, for good, with a
// message saying which value differs on which side.

#include <optional>
#include <span>
#include <string>

#include "flatfloor/link/receiver.hpp"

namespace flatfloor::link {

class Session {
 public:
  enum class State { waiting_for_hello, running, refused };

  // The local hello fixes the message format and, through the role, what this end receives.
  explicit Session(Hello local);

  // This end's hello, to send at start (and again, until the peer's has come).
  Frame hello();
  // A message for the peer; an error while not running or when the message cannot be encoded.
  std::optional<FieldError> prepare(const Message& message, Frame& out);
  // One received frame: the peer's hello is checked here and not returned; anything else is
  // returned only while running (before that it is counted as a reject).
  std::optional<Message> accept(std::span<const std::uint8_t> bytes);

  State state() const { return state_; }
  // True when this end owes the peer its hello: the peer's came, and nothing else has come from
  // it since this end last sent its own, so the peer may not have heard this end (a noisy line
  // loses frames) and would wait for ever. Sending hello() pays it. Both ends answering only
  // then stop as soon as either has heard a command or telemetry: no hello ping-pong.
  bool hello_owed() const { return hello_owed_; }
  // Why the session refused to run (empty otherwise).
  const std::string& refusal() const { return refusal_; }
  const LinkCounters& counters() const { return receiver_.counters(); }

 private:
  Hello local_;
  Sender sender_;
  Receiver receiver_;
  State state_ = State::waiting_for_hello;
  bool hello_owed_ = false;
  bool message_since_hello_ = false;  // from the peer, since this end's last hello
  std::string refusal_;
};

}  // namespace flatfloor::link
