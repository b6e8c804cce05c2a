#pragma once
// The frame check: CRC-32C (Castagnoli), "CRC-32/ISCSI" in Greg Cook's catalogue:
// width 32, poly 0x1EDC6F41 (reflected 0x82F63B78), init 0xFFFFFFFF, refin and refout true,
// xorout 0xFFFFFFFF, check value over the ASCII bytes "123456789" = 0xE3069283.
// Chosen over CRC-32/ISO-HDLC (zlib's) because Castagnoli's polynomial keeps a larger Hamming
// distance at the lengths of our frames (Castagnoli 1993; Koopman 2002), and a CRC-16 cannot give
// the "zero wrong frames in 10^7 damaged ones" against byte-level damage.

#include <cstdint>
#include <span>

namespace flatfloor::link {

inline constexpr std::uint32_t crc32c_check_value = 0xE3069283U;

// The hardware's CRC32C instructions where the CPU has them (SSE4.2 on x86-64, ARMv8's CRC on
// aarch64; asked once, at the first call), else the table method. Allocation-free.
std::uint32_t crc32c(std::span<const std::uint8_t> bytes);

using Crc32cFunction = std::uint32_t (*)(std::span<const std::uint8_t> bytes);
// The hardware variant crc32c uses, or nullptr where this CPU or build has none; for the tests
// and the benchmark, which hold it against the table method.
Crc32cFunction crc32c_hardware();
// The portable method, one byte at a time through a 256-entry table: the fallback, and the
// reference the hardware variants are tested against.
std::uint32_t crc32c_table(std::span<const std::uint8_t> bytes);

}  // namespace flatfloor::link
