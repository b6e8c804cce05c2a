# libFuzzer targets, one per decoder. Configure with clang and the sanitizers of tools/fuzz-smoke.sh,
# which builds and runs them; the long run is documented in docs/protocol.md.
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "FLATFLOOR_FUZZERS needs clang (libFuzzer): -DCMAKE_CXX_COMPILER=clang++")
endif()
foreach(target fuzz_serial fuzz_frame fuzz_isotp fuzz_candump)
  add_executable(${target} ${target}.cpp)
  target_link_libraries(${target} PRIVATE flatfloor_link flatfloor_options)
  target_compile_options(${target} PRIVATE -fsanitize=fuzzer)
  target_link_options(${target} PRIVATE -fsanitize=fuzzer)
endforeach()
