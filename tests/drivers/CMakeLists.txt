# The drivers with their node emulators. One source, two buses: the loopback (unit) and kernel
# SocketCAN on vcan0 (vcan: run by tests/rig/vcan-run, fails without kernel CAN).
flatfloor_test(test_drivers SOURCES test_conversation.cpp
  DEPS flatfloor_drivers flatfloor_plant_nodes flatfloor_onboard LABELS unit)
flatfloor_test(test_drivers_vcan SOURCES test_conversation.cpp
  DEPS flatfloor_drivers flatfloor_plant_nodes flatfloor_onboard LABELS vcan)
target_compile_definitions(test_drivers_vcan PRIVATE FLATFLOOR_DRIVERS_VCAN=1)
flatfloor_test(test_device_protocol SOURCES test_protocol.cpp
  DEPS flatfloor_device_protocol LABELS unit)
# The DBC check of a candump capture, run by tests/rig/drivers-candump.sh.
flatfloor_executable(drivers-candump-check SOURCES candump_check.cpp
  DEPS flatfloor_device_protocol flatfloor_link fmt::fmt)
# can-utils as an independent peer (kernel CAN: run by tests/rig/vcan-run with the vcan label).
add_test(NAME drivers_cansend COMMAND ${PROJECT_SOURCE_DIR}/tests/rig/drivers-cansend.sh ${CMAKE_BINARY_DIR})
add_test(NAME drivers_candump COMMAND ${PROJECT_SOURCE_DIR}/tests/rig/drivers-candump.sh ${CMAKE_BINARY_DIR})
set_tests_properties(drivers_cansend drivers_candump PROPERTIES LABELS vcan TIMEOUT 120)
# The node emulator's CLI refuses a tick or heartbeat period that would round to zero nanoseconds
# (a zero tick divided by zero, a zero period never elapsed). Parsing fails before any bus opens.
if(TARGET flatfloor-can-devices)
  add_test(NAME DeviceProtocolCli.TickBelowOneMicrosecondIsRefused
    COMMAND flatfloor-can-devices node --kind counters --tick-us 0.0005)
  add_test(NAME DeviceProtocolCli.HeartbeatBelowOneMillisecondIsRefused
    COMMAND flatfloor-can-devices node --kind dacs --heartbeat-ms 1e-7)
  set_tests_properties(DeviceProtocolCli.TickBelowOneMicrosecondIsRefused PROPERTIES
    LABELS unit PASS_REGULAR_EXPRESSION "--tick-us: Value 0.0005 not in range")
  set_tests_properties(DeviceProtocolCli.HeartbeatBelowOneMillisecondIsRefused PROPERTIES
    LABELS unit PASS_REGULAR_EXPRESSION "--heartbeat-ms: Value 1e-7 not in range")
endif()
