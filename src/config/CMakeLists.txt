# The project's config files and the report's .DAT layouts, validated: the machinery the loaders
# share (each keeps its own field table). The onboard executive uses it, so standard library, fmt
# and toml++ only, as src/onboard/CMakeLists.txt requires.
flatfloor_library(flatfloor_config
  SOURCES
    dat_records.cpp
    field_table.cpp
    readable_file.cpp
    toml_table.cpp)
target_link_libraries(flatfloor_config PRIVATE fmt::fmt)
# Public: toml_table.hpp includes toml++, so every user must see it in the same mode (Debian's
# shared library on the host, cmake/cross/packages.cmake's static one in a cross build).
target_link_libraries(flatfloor_config PUBLIC tomlplusplus::tomlplusplus)
