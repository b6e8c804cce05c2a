// drivers-candump-check DBC LOG: every device frame of a candump -L log, decoded by the project's
// decoder (flatfloor::drivers::describe) and by the DBC reader of dbc.hpp: the two must agree on
// the message name and every signal, and every frame on a DBC device identifier must decode.
// Prints one line per disagreement and a summary; exit 0 when there is none and at least one
// device frame was checked. Run by tests/rig/drivers-candump.sh on a capture of a real exchange.

#include <fmt/format.h>

#include <fstream>
#include <iostream>
#include <set>
#include <string>

#include "dbc.hpp"
#include "flatfloor/drivers/protocol.hpp"
#include "flatfloor/link/dissector.hpp"

int main(int argc, char** argv) {
  using namespace flatfloor;
  if (argc != 3) {
    std::cerr << "usage: drivers-candump-check DBC LOG\n";
    return 2;
  }
  try {
    const drivers::testing::Dbc dbc(argv[1]);
    std::ifstream log(argv[2]);
    if (!log) throw std::runtime_error(std::string("cannot open ") + argv[2]);
    std::string line;
    int number = 0, checked = 0, bad = 0;
    std::set<std::string> names;
    while (std::getline(log, line)) {
      ++number;
      const auto frame = link::parse_candump_line(line);
      if (!frame) {
        std::cout << fmt::format("line {}: unreadable: {}\n", number, line);
        ++bad;
        continue;
      }
      const auto ours = drivers::describe(*frame);
      const auto* message = dbc.message(frame->id);
      const bool device = message != nullptr && !message->signals.empty() &&
                          message->signals.front().little_endian;
      if (!ours && !device) continue;  // the link's frames and others
      std::string name;
      const auto theirs = dbc.decode(*frame, &name);
      if (!ours || !theirs) {
        std::cout << fmt::format("line {}: {} by the project's decoder, {} by the DBC: {}\n", number,
                                 ours ? "decoded" : "rejected", theirs ? "decoded" : "rejected", line);
        ++bad;
        continue;
      }
      const auto [our_name, our_signals] = drivers::testing::split_description(*ours);
      if (our_name != name || our_signals != *theirs || frame->dlc > message->dlc) {
        std::cout << fmt::format("line {}: the decoder says '{}', the DBC {} (DLC {}): {}\n", number,
                                 *ours, name, message->dlc, line);
        ++bad;
        continue;
      }
      ++checked;
      names.insert(name);
    }
    std::string seen;
    for (const auto& n : names) seen += (seen.empty() ? "" : " ") + n;
    std::cout << fmt::format("drivers-candump-check: {} device frames agree with the DBC, {} "
                             "disagree; messages seen: {}\n",
                             checked, bad, seen);
    return bad == 0 && checked > 0 ? 0 : 1;
  } catch (const std::exception& e) {
    std::cerr << "drivers-candump-check: " << e.what() << '\n';
    return 2;
  }
}
