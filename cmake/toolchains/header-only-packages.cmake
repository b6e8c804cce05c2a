# fmt and toml++ for a cross build. Debian ships their package configs for the build host's
# architecture only, and those import x86-64 shared libraries; the onboard side uses both header-only
# (FMT_HEADER_ONLY, TOML_HEADER_ONLY), and their headers are the same for every architecture. These
# targets have the names the project links against, with the headers and nothing else.
find_path(FLATFLOOR_FMT_INCLUDE fmt/format.h REQUIRED)
add_library(fmt::fmt-header-only INTERFACE IMPORTED)
target_include_directories(fmt::fmt-header-only SYSTEM INTERFACE ${FLATFLOOR_FMT_INCLUDE})
target_compile_definitions(fmt::fmt-header-only INTERFACE FMT_HEADER_ONLY=1)

find_path(FLATFLOOR_TOMLPLUSPLUS_INCLUDE toml++/toml.h REQUIRED)
add_library(tomlplusplus::tomlplusplus INTERFACE IMPORTED)
target_include_directories(tomlplusplus::tomlplusplus SYSTEM INTERFACE
                           ${FLATFLOOR_TOMLPLUSPLUS_INCLUDE})
target_compile_definitions(tomlplusplus::tomlplusplus INTERFACE TOML_HEADER_ONLY=1)
