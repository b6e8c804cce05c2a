# fmt and toml++ for a cross build. Debian ships their package configs for the build host's
# architecture only, and those import x86-64 shared libraries. Their headers are the same for every
# architecture, so each library's implementation is compiled here once, as a static library with
# the target name the project links against (a header-only mode would compile it again in every
# file that includes it: 8-10 s of compile per file).
find_path(FLATFLOOR_FMT_INCLUDE fmt/format.h REQUIRED)
add_library(flatfloor_cross_fmt STATIC ${CMAKE_CURRENT_LIST_DIR}/fmt.cpp)
target_include_directories(flatfloor_cross_fmt SYSTEM PUBLIC ${FLATFLOOR_FMT_INCLUDE})
add_library(fmt::fmt ALIAS flatfloor_cross_fmt)

find_path(FLATFLOOR_TOMLPLUSPLUS_INCLUDE toml++/toml.h REQUIRED)
add_library(flatfloor_cross_tomlplusplus STATIC ${CMAKE_CURRENT_LIST_DIR}/tomlplusplus.cpp)
target_include_directories(flatfloor_cross_tomlplusplus SYSTEM PUBLIC
                           ${FLATFLOOR_TOMLPLUSPLUS_INCLUDE})
target_compile_definitions(flatfloor_cross_tomlplusplus PUBLIC TOML_HEADER_ONLY=0)
add_library(tomlplusplus::tomlplusplus ALIAS flatfloor_cross_tomlplusplus)
