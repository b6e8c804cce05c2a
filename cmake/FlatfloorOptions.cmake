# Project-wide compile options, applied through one interface target so every library and
# executable gets the same warnings and sanitizers.
add_library(flatfloor_options INTERFACE)
target_compile_options(flatfloor_options INTERFACE -Wall -Wextra -Wpedantic)
if(FLATFLOOR_WERROR)
  target_compile_options(flatfloor_options INTERFACE -Werror)
endif()
if(FLATFLOOR_SANITIZE)
  target_compile_options(flatfloor_options INTERFACE
    -fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer)
  target_link_options(flatfloor_options INTERFACE -fsanitize=address,undefined)
endif()

# flatfloor_library(NAME SOURCES ... DEPS ...): one area's library, public headers in include/.
function(flatfloor_library name)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS" ${ARGN})
  add_library(${name} STATIC ${ARG_SOURCES})
  target_include_directories(${name} PUBLIC ${PROJECT_SOURCE_DIR}/include
                                     PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(${name} PUBLIC ${ARG_DEPS} PRIVATE flatfloor_options)
endfunction()

# flatfloor_executable(NAME SOURCES ... DEPS ...): a thin main, built into build/bin/.
function(flatfloor_executable name)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_DEPS} flatfloor_options)
endfunction()

# flatfloor_test(NAME SOURCES ... DEPS ... LABELS ... [PROPERTIES ...]): one GoogleTest program,
# registered with ctest (PROPERTIES: more ctest properties of its tests, e.g. RUN_SERIAL TRUE).
# Label "unit" marks tests that the sanitizer build also runs. tests/common holds helpers they share.
function(flatfloor_test name)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS;LABELS;PROPERTIES" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_DEPS} GTest::gtest GTest::gtest_main flatfloor_options)
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/tests/common)
  target_compile_definitions(${name} PRIVATE
    FLATFLOOR_SOURCE_DIR="${PROJECT_SOURCE_DIR}" FLATFLOOR_BINARY_DIR="${PROJECT_BINARY_DIR}")
  gtest_discover_tests(${name} PROPERTIES LABELS "${ARG_LABELS}" ${ARG_PROPERTIES}
                       DISCOVERY_TIMEOUT 60)
endfunction()
