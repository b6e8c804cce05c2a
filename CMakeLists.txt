cmake_minimum_required(VERSION 3.25)
project(flatfloor VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()

option(FLATFLOOR_WERROR "Treat compiler warnings as errors (CI sets this)" OFF)
option(FLATFLOOR_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(FLATFLOOR_BENCHMARKS "Build the Google Benchmark programs in bench/" ON)
option(FLATFLOOR_FUZZERS "Build the libFuzzer targets (needs clang)" OFF)
# The vehicle's build (cmake/toolchains/aarch64-linux-gnu.cmake forces it): the on-board executive,
# the link and config code it links, and their unit tests; nothing that needs the mainframe's or
# the benchmarks' compiled dependencies.
option(FLATFLOOR_ONBOARD_ONLY "Build only flatfloor-onboard, what it links and their unit tests" OFF)
if(FLATFLOOR_ONBOARD_ONLY)
  set(FLATFLOOR_BENCHMARKS OFF CACHE BOOL "" FORCE)
endif()

set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
set(CMAKE_LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)
set(CMAKE_ARCHIVE_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)

include(cmake/FlatfloorOptions.cmake)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(CLI11 REQUIRED)
find_package(Threads REQUIRED)
if(CMAKE_CROSSCOMPILING)
  include(cmake/cross/packages.cmake)
else()
  find_package(tomlplusplus REQUIRED)
  find_package(fmt REQUIRED)
endif()

add_subdirectory(src)
if(NOT FLATFLOOR_ONBOARD_ONLY)
  add_subdirectory(calib)
endif()

include(CTest)
if(BUILD_TESTING)
  if(CMAKE_CROSSCOMPILING)
    # Debian's libgtest-dev is built for the host only; its sources (package googletest) build
    # for any target, and define the same GTest:: targets.
    set(INSTALL_GTEST OFF CACHE BOOL "" FORCE)
    add_subdirectory(/usr/src/googletest ${CMAKE_BINARY_DIR}/googletest EXCLUDE_FROM_ALL)
  else()
    find_package(GTest REQUIRED)
  endif()
  add_subdirectory(tests)
endif()
if(FLATFLOOR_BENCHMARKS)
  find_package(benchmark REQUIRED)
  add_subdirectory(bench)
endif()
