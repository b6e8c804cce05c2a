# Cross build for the vehicle's board: 64-bit Arm Linux with Debian's g++-aarch64-linux-gnu, tests
# run under qemu-user (tools/aarch64-test.sh). Only the on-board executive and what it links are
# built (FLATFLOOR_ONBOARD_ONLY): the mainframe's and the benchmarks' compiled dependencies exist
# for the build host only.
set(CMAKE_SYSTEM_NAME Linux)
set(CMAKE_SYSTEM_PROCESSOR aarch64)

set(CMAKE_C_COMPILER aarch64-linux-gnu-gcc)
set(CMAKE_CXX_COMPILER aarch64-linux-gnu-g++)
# GCC fuses a * b + c into one fused multiply-add wherever the target has it, and every aarch64
# has it (x86-64 without -march does not). A fused result differs in the last bit, and at the
# executive's exact branch points (G's regimes, the deadbands) a last bit picks another branch:
# the board must compute what the host's tests checked, so no contraction.
set(CMAKE_C_FLAGS_INIT -ffp-contract=off)
set(CMAKE_CXX_FLAGS_INIT -ffp-contract=off)

# ctest and gtest_discover_tests run every test program through this. -L points qemu at the
# cross sysroot's dynamic loader and libraries (libstdc++, libc).
set(CMAKE_CROSSCOMPILING_EMULATOR qemu-aarch64 -L /usr/aarch64-linux-gnu)

# Libraries come from the cross sysroot only; programs (the build's tools) from the host. Eigen
# and CLI11 are header-only and their package configs (in /usr/share) are the host's: their
# headers do not depend on the architecture. fmt and toml++ ship configs for the host's
# architecture only, which import x86-64 libraries: cmake/cross/packages.cmake stands in for them.
set(CMAKE_FIND_ROOT_PATH /usr/aarch64-linux-gnu)
set(CMAKE_FIND_ROOT_PATH_MODE_PROGRAM NEVER)
set(CMAKE_FIND_ROOT_PATH_MODE_LIBRARY ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_INCLUDE BOTH)
set(CMAKE_FIND_ROOT_PATH_MODE_PACKAGE BOTH)

set(FLATFLOOR_ONBOARD_ONLY ON CACHE BOOL "Build only the on-board executive (forced by the aarch64 toolchain)" FORCE)
