# The TOM-B executive, routine by routine (report ch. 4, Appendix 7), against hand-worked numbers.
foreach(part thrusters motors decision update executive periodic_loop allocator)
  flatfloor_test(test_onboard_${part} SOURCES test_onboard_${part}.cpp DEPS flatfloor_onboard
                 LABELS unit)
endforeach()
flatfloor_test(test_onboard_config SOURCES test_onboard_config.cpp
               DEPS flatfloor_onboard GTest::gmock LABELS unit)
# Counting allocations interposes malloc, which the sanitizers own.
if(NOT FLATFLOOR_SANITIZE)
  flatfloor_test(test_onboard_allocation SOURCES test_onboard_allocation.cpp
                 DEPS flatfloor_onboard LABELS unit)
endif()
# The executive against the plant's rigid-body model (the plant is not part of the vehicle's build).
if(TARGET flatfloor_plant_in_process)
  flatfloor_test(test_closed_loop SOURCES test_closed_loop.cpp DEPS flatfloor_plant_in_process
                 LABELS unit)
endif()
# flatfloor-onboard's core on a pty link, the test as the mainframe.
flatfloor_test(test_onboard_runner SOURCES test_onboard_runner.cpp
               DEPS flatfloor_onboard_runner GTest::gmock LABELS unit)
target_link_libraries(test_onboard_runner PRIVATE util)
# flatfloor-onboard --lockstep's two halves: the link that waits for its peer's bytes, and the
# thread that turns the plant's ticks into the executive's clock.
flatfloor_test(test_onboard_lockstep SOURCES test_onboard_lockstep.cpp
               DEPS flatfloor_onboard_runner LABELS unit)
target_link_libraries(test_onboard_lockstep PRIVATE util)
flatfloor_test(test_onboard_device_log SOURCES test_onboard_device_log.cpp
               DEPS flatfloor_onboard_runner flatfloor_log LABELS unit)
# The board's install: the systemd unit verified, its command line's configs checked by the
# program itself (--check-config); the vehicle's build runs it under its emulator.
add_test(NAME board_install COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/board_install.sh
         ${CMAKE_BINARY_DIR} ${CMAKE_CROSSCOMPILING_EMULATOR})
set_tests_properties(board_install PROPERTIES LABELS unit)
