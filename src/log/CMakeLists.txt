# The run log (docs/log.md): writer, reader and the CSV converter; and every output file's one
# writer (output.hpp), which the CSV converter and every other tool use. The vehicle logs too, so this
# builds in the aarch64 build: standard library and fmt only (a queued writer has a thread). The records' CRC-32C is
# the link's (include/flatfloor/link/crc32c.hpp, library flatfloor_crc32c); linked privately.
flatfloor_library(flatfloor_log
  SOURCES
    csv.cpp
    format.cpp
    output.cpp
    reader.cpp
    writer.cpp)
target_link_libraries(flatfloor_log PRIVATE flatfloor_crc32c fmt::fmt Threads::Threads)
