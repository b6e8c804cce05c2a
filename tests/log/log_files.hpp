#pragma once
// Byte-level helpers for the log tests: whole files as bytes, and records built by hand from
// docs/log.md, so that the tests check the writer and the reader against the document rather
// than against each other.

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "flatfloor/link/crc32c.hpp"

namespace flatfloor::log::testing {

using Bytes = std::vector<std::uint8_t>;

inline Bytes read_bytes(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), {}};
}

inline void write_bytes(const std::filesystem::path& file, const Bytes& bytes) {
  std::ofstream out(file, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
}

inline void put16(Bytes& out, std::uint16_t v) {
  out.push_back(static_cast<std::uint8_t>(v));
  out.push_back(static_cast<std::uint8_t>(v >> 8));
}
inline void put32(Bytes& out, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) out.push_back(static_cast<std::uint8_t>(v >> (8 * i)));
}
inline void put64(Bytes& out, std::uint64_t v) {
  for (int i = 0; i < 8; ++i) out.push_back(static_cast<std::uint8_t>(v >> (8 * i)));
}
inline void put_text(Bytes& out, const std::string& text) {
  out.push_back(static_cast<std::uint8_t>(text.size()));
  out.insert(out.end(), text.begin(), text.end());
}

// A record: body length, type, stream id, body, CRC-32C over all of it before the CRC.
inline Bytes record(std::uint16_t type, std::uint16_t stream, const Bytes& body) {
  Bytes out;
  put32(out, static_cast<std::uint32_t>(body.size()));
  put16(out, type);
  put16(out, stream);
  out.insert(out.end(), body.begin(), body.end());
  put32(out, link::crc32c(out));
  return out;
}

// A file header: magic, version, producer, CRC-32C.
inline Bytes file_header(const std::string& producer, std::uint16_t version = 1) {
  Bytes out = {0x89, 'F', 'F', 'L', 'O', 'G', '\r', '\n'};
  put16(out, version);
  put16(out, static_cast<std::uint16_t>(producer.size()));
  out.insert(out.end(), producer.begin(), producer.end());
  put32(out, link::crc32c(out));
  return out;
}

}  // namespace flatfloor::log::testing
