# The link: frame codec (header, words, CRC-32C, COBS, ISO-TP segmentation), messages, transports
# (serial termios, CAN) and the TDRSS link emulator.
# CRC-32C alone: the run log checks its records with the link's checksum, nothing else of it.
flatfloor_library(flatfloor_crc32c SOURCES crc32c.cpp)
flatfloor_library(flatfloor_link
  SOURCES
    cobs.cpp
    config.cpp
    dissector.cpp
    emulator.cpp
    frame.cpp
    isotp.cpp
    messages.cpp
    receiver.cpp
    sequence.cpp
    serial_framing.cpp
    serial_port.cpp
    session.cpp
  DEPS flatfloor_types flatfloor_can flatfloor_crc32c)
# fmt, and toml++ through flatfloor_config: both build for the vehicle as well (Debian's for the
# host, cmake/cross/packages.cmake's in a cross build).
target_link_libraries(flatfloor_link PRIVATE fmt::fmt flatfloor_config)

flatfloor_executable(flatfloor-link SOURCES tools/flatfloor_link.cpp DEPS flatfloor_link flatfloor_log
  CLI11::CLI11)
flatfloor_executable(flatfloor-link-emu SOURCES tools/flatfloor_link_emu.cpp
  DEPS flatfloor_link flatfloor_lockstep flatfloor_log CLI11::CLI11 fmt::fmt)
