#pragma once
// A small reader of config/flatfloor.dbc, independent of the project's own decoder: messages
// (BO_) and their little-endian signals (SG_ ...@1), enough to decode a frame into signal values
// and check them against what the project's decoder says. Big-endian signals (the link's ISO-TP
// bytes, @0) are read but never decoded: those messages are not device frames.

#include <cstdint>
#include <fstream>
#include <map>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "flatfloor/can/frame.hpp"

namespace flatfloor::drivers::testing {

struct DbcSignal {
  std::string name;
  int start = 0;
  int length = 0;
  bool little_endian = true;
  bool is_signed = false;
  double minimum = 0;
  double maximum = 0;
};

struct DbcMessage {
  std::uint32_t id = 0;
  std::string name;
  int dlc = 0;
  std::vector<DbcSignal> signals;
};

class Dbc {
 public:
  explicit Dbc(const std::string& path) {
    std::ifstream in(path);
    if (!in) throw std::runtime_error("cannot open " + path);
    std::string line;
    DbcMessage* current = nullptr;
    int number = 0;
    while (std::getline(in, line)) {
      ++number;
      std::istringstream words(line);
      std::string tag;
      words >> tag;
      if (tag == "BO_") {
        DbcMessage m;
        std::string name, dlc;
        words >> m.id >> name >> m.dlc;
        m.name = name.substr(0, name.size() - 1);  // "NAME:"
        current = &messages_[m.id];
        *current = m;
      } else if (tag == "SG_" && current != nullptr) {
        // SG_ NAME : start|length@order sign (factor,offset) [min|max] "unit" receivers
        DbcSignal s;
        std::string colon, layout, scale, range;
        words >> s.name >> colon >> layout >> scale >> range;
        char bar = 0, at = 0, order = 0, sign = 0, lb = 0, mid = 0;
        std::istringstream l(layout);
        l >> s.start >> bar >> s.length >> at >> order >> sign;
        std::istringstream r(range);
        r >> lb >> s.minimum >> mid >> s.maximum;
        if (colon != ":" || bar != '|' || at != '@' || (sign != '+' && sign != '-'))
          throw std::runtime_error(path + ":" + std::to_string(number) + ": unreadable SG_ line");
        s.little_endian = order == '1';
        s.is_signed = sign == '-';
        current->signals.push_back(s);
      } else if (!tag.empty()) {
        current = nullptr;
      }
    }
  }

  const DbcMessage* message(std::uint32_t id) const {
    const auto it = messages_.find(id);
    return it == messages_.end() ? nullptr : &it->second;
  }
  const std::map<std::uint32_t, DbcMessage>& messages() const { return messages_; }

  // The frame's signals that lie inside its DLC, by name; nullopt if the DBC has no such
  // message or a value lies outside the DBC's [min|max].
  std::optional<std::map<std::string, std::int64_t>> decode(const can::Frame& f,
                                                            std::string* name = nullptr) const {
    const auto* m = message(f.id);
    if (m == nullptr || f.extended || f.remote || f.error) return std::nullopt;
    std::uint64_t raw = 0;
    for (int k = 7; k >= 0; --k) raw = (raw << 8) | f.data[static_cast<std::size_t>(k)];
    std::map<std::string, std::int64_t> out;
    for (const auto& s : m->signals) {
      if (!s.little_endian) return std::nullopt;
      if (s.start + s.length > 8 * f.dlc) continue;
      std::uint64_t v = (raw >> s.start) & ((std::uint64_t{1} << s.length) - 1);
      std::int64_t value = static_cast<std::int64_t>(v);
      if (s.is_signed && (v >> (s.length - 1)) != 0)
        value -= static_cast<std::int64_t>(std::uint64_t{1} << s.length);
      if (static_cast<double>(value) < s.minimum || static_cast<double>(value) > s.maximum)
        return std::nullopt;
      out[s.name] = value;
    }
    if (name != nullptr) *name = m->name;
    return out;
  }

 private:
  std::map<std::uint32_t, DbcMessage> messages_;
};

// "NAME SIG=1 SIG=-2" (the project's decoder) as a name and a map.
inline std::pair<std::string, std::map<std::string, std::int64_t>> split_description(
    const std::string& text) {
  std::istringstream words(text);
  std::pair<std::string, std::map<std::string, std::int64_t>> out;
  words >> out.first;
  std::string pair;
  while (words >> pair) {
    const auto eq = pair.find('=');
    out.second[pair.substr(0, eq)] = std::stoll(pair.substr(eq + 1));
  }
  return out;
}

}  // namespace flatfloor::drivers::testing
