# The project's config files and the report's .DAT layouts, validated: the machinery the loaders
# share (each keeps its own field table). The onboard executive uses it, so standard library, fmt
# and toml++ header-only only, as src/onboard/CMakeLists.txt requires.
flatfloor_library(flatfloor_config
  SOURCES
    dat_records.cpp
    field_table.cpp
    readable_file.cpp
    toml_table.cpp)
target_link_libraries(flatfloor_config PRIVATE fmt::fmt-header-only)
# Debian's tomlplusplus::tomlplusplus links its x86-64 shared library; the header-only mode needs
# nothing but the headers, which an aarch64 build can use as they are. Public: toml_table.hpp
# includes toml++, so every user must see it in the same mode.
get_target_property(toml_include tomlplusplus::tomlplusplus INTERFACE_INCLUDE_DIRECTORIES)
target_include_directories(flatfloor_config SYSTEM PUBLIC ${toml_include})
target_compile_definitions(flatfloor_config PUBLIC TOML_HEADER_ONLY=1)
