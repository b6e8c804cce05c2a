#pragma once
// Consistent Overhead Byte Stuffing (Cheshire and Baker, 1999): rewrites a block so that it holds no
// 0x00 byte, at a cost of one byte per 254, so that 0x00 can delimit frames on a serial line. A
// receiver resynchronises at the next 0x00 whatever the damage before it.

#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>

namespace flatfloor::link {

// Largest encoding of n bytes.
constexpr std::size_t cobs_max_encoded_size(std::size_t n) { return n + n / 254 + 1; }

// Encodes in into out, which holds at least cobs_max_encoded_size(in.size()) bytes; returns the
// encoded length.
std::size_t cobs_encode(std::span<const std::uint8_t> in, std::span<std::uint8_t> out);

// Decodes an encoded block (without its delimiter) into out; nullopt when the block holds a 0x00,
// a code byte points past its end, or out is too small.
std::optional<std::size_t> cobs_decode(std::span<const std::uint8_t> in,
                                       std::span<std::uint8_t> out);

}  // namespace flatfloor::link
