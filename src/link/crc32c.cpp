#include "flatfloor/link/crc32c.hpp"

#include <array>
#include <cstring>

#if defined(__x86_64__)
#include <nmmintrin.h>
#elif defined(__aarch64__)
#include <arm_acle.h>
#include <asm/hwcap.h>
#include <sys/auxv.h>
#endif

namespace flatfloor::link {
namespace {

constexpr std::uint32_t reflected_polynomial = 0x82F63B78U;

constexpr std::array<std::uint32_t, 256> make_table() {
  std::array<std::uint32_t, 256> table{};
  for (std::uint32_t i = 0; i < 256; ++i) {
    std::uint32_t crc = i;
    for (int bit = 0; bit < 8; ++bit) crc = (crc >> 1) ^ ((crc & 1U) != 0 ? reflected_polynomial : 0);
    table[i] = crc;
  }
  return table;
}

constexpr std::array<std::uint32_t, 256> table = make_table();

// memcpy, not a cast: the frame and log buffers are byte arrays at any alignment.
[[maybe_unused]] std::uint64_t load64(const std::uint8_t* p) {
  std::uint64_t word;
  std::memcpy(&word, p, sizeof word);
  return word;
}

// The instructions take the reflected CRC in little-endian byte order, which is the table
// method's bit order: eight bytes at a time, then the tail one byte at a time.
#if defined(__x86_64__)
__attribute__((target("sse4.2"))) std::uint32_t crc32c_sse42(std::span<const std::uint8_t> bytes) {
  std::uint64_t crc = 0xFFFFFFFFU;
  const std::uint8_t* p = bytes.data();
  std::size_t n = bytes.size();
  for (; n >= 8; n -= 8, p += 8) crc = _mm_crc32_u64(crc, load64(p));
  auto crc32 = static_cast<std::uint32_t>(crc);
  for (; n > 0; --n, ++p) crc32 = _mm_crc32_u8(crc32, *p);
  return crc32 ^ 0xFFFFFFFFU;
}

Crc32cFunction choose_hardware() {
  __builtin_cpu_init();
  return __builtin_cpu_supports("sse4.2") ? crc32c_sse42 : nullptr;
}
#elif defined(__aarch64__)
__attribute__((target("+crc"))) std::uint32_t crc32c_armv8(std::span<const std::uint8_t> bytes) {
  std::uint32_t crc = 0xFFFFFFFFU;
  const std::uint8_t* p = bytes.data();
  std::size_t n = bytes.size();
  for (; n >= 8; n -= 8, p += 8) crc = __crc32cd(crc, load64(p));
  for (; n > 0; --n, ++p) crc = __crc32cb(crc, *p);
  return crc ^ 0xFFFFFFFFU;
}

Crc32cFunction choose_hardware() {
  return (getauxval(AT_HWCAP) & HWCAP_CRC32) != 0 ? crc32c_armv8 : nullptr;
}
#else
Crc32cFunction choose_hardware() { return nullptr; }
#endif

}  // namespace

std::uint32_t crc32c_table(std::span<const std::uint8_t> bytes) {
  std::uint32_t crc = 0xFFFFFFFFU;
  for (const std::uint8_t byte : bytes) crc = (crc >> 8) ^ table[(crc ^ byte) & 0xFFU];
  return crc ^ 0xFFFFFFFFU;
}

Crc32cFunction crc32c_hardware() {
  static const Crc32cFunction chosen = choose_hardware();
  return chosen;
}

std::uint32_t crc32c(std::span<const std::uint8_t> bytes) {
  static const Crc32cFunction chosen = [] {
    const Crc32cFunction hardware = crc32c_hardware();
    return hardware != nullptr ? hardware : crc32c_table;
  }();
  return chosen(bytes);
}

}  // namespace flatfloor::link
