#pragma once
// The byte layout of docs/log.md, shared by the writer and the reader so that the two cannot
// disagree: constants, little-endian stores and loads, and the rules for names.

#include "flatfloor/log/log.hpp"

#include <array>
#include <bit>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <string_view>

namespace flatfloor::log::format {

// PNG's trick: the high-bit first byte catches a 7-bit transfer, "\r\n" a line-ending conversion.
inline constexpr std::array<std::uint8_t, 8> magic = {0x89, 'F', 'F', 'L', 'O', 'G', '\r', '\n'};
inline constexpr std::size_t file_header_fixed_bytes = 12;  // magic, version, producer length
inline constexpr std::size_t crc_bytes = 4;
inline constexpr std::size_t record_header_bytes = 8;  // body length, type, stream id
inline constexpr std::size_t record_overhead = record_header_bytes + crc_bytes;

inline constexpr std::uint16_t type_declaration = 1;
inline constexpr std::uint16_t type_sample = 2;

inline constexpr std::uint8_t flag_bytes = 0x01;
inline constexpr std::size_t sample_head_bytes = 10;  // t_ns, value count
inline constexpr std::size_t max_streams = 65536;     // ids are 16 bits
inline constexpr std::size_t max_record_body =
    sample_head_bytes + 8 * max_columns + max_sample_bytes;

inline void store16(std::uint8_t* out, std::uint16_t v) {
  out[0] = static_cast<std::uint8_t>(v);
  out[1] = static_cast<std::uint8_t>(v >> 8);
}
inline void store32(std::uint8_t* out, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) out[i] = static_cast<std::uint8_t>(v >> (8 * i));
}
inline void store64(std::uint8_t* out, std::uint64_t v) {
  for (int i = 0; i < 8; ++i) out[i] = static_cast<std::uint8_t>(v >> (8 * i));
}
inline std::uint16_t load16(const std::uint8_t* in) {
  return static_cast<std::uint16_t>(in[0] | (in[1] << 8));
}
inline std::uint32_t load32(const std::uint8_t* in) {
  std::uint32_t v = 0;
  for (int i = 0; i < 4; ++i) v |= static_cast<std::uint32_t>(in[i]) << (8 * i);
  return v;
}
inline std::uint64_t load64(const std::uint8_t* in) {
  std::uint64_t v = 0;
  for (int i = 0; i < 8; ++i) v |= static_cast<std::uint64_t>(in[i]) << (8 * i);
  return v;
}
inline void store_double(std::uint8_t* out, double v) { store64(out, std::bit_cast<std::uint64_t>(v)); }
inline double load_double(const std::uint8_t* in) { return std::bit_cast<double>(load64(in)); }

// What is wrong with a name, or empty if nothing. `kind` is "stream name", "column name", "unit"
// or "producer"; the rules are docs/log.md's "Names".
std::string name_problem(std::string_view kind, std::string_view text);
// What is wrong with a whole declaration (names, counts, duplicates), or empty.
std::string spec_problem(const StreamSpec& spec);

}  // namespace flatfloor::log::format
