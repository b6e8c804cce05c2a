# The flatfloor-onboard program: its core (run_onboard, the link transports, the lockstep clock,
# the real-time settings) as a library the tests drive in-process, and thin mains. Standard
# library, Linux, Eigen, fmt and the project's own code only, so that it builds for
# the vehicle's board (tools/aarch64-test.sh).
flatfloor_library(flatfloor_onboard_runner
  SOURCES
    device_log.cpp
    link_transport.cpp
    lockstep_clock.cpp
    lockstep_driver.cpp
    realtime.cpp
    runner.cpp
  DEPS flatfloor_onboard flatfloor_link flatfloor_can flatfloor_lockstep flatfloor_log)
target_link_libraries(flatfloor_onboard_runner PRIVATE fmt::fmt)

flatfloor_executable(flatfloor-onboard SOURCES main.cpp device_factory.cpp
  DEPS flatfloor_onboard_runner flatfloor_drivers CLI11::CLI11)
target_link_libraries(flatfloor-onboard PRIVATE fmt::fmt)
# The host build can run the devices on the simulation's userspace bus (udp:GROUP:PORT); the
# vehicle's build (FLATFLOOR_ONBOARD_ONLY) has no such library, so SocketCAN is all it knows.
if(TARGET flatfloor_can_udp)
  target_link_libraries(flatfloor-onboard PRIVATE flatfloor_can_udp)
  target_compile_definitions(flatfloor-onboard PRIVATE FLATFLOOR_SIM_BUS)
endif()
flatfloor_executable(flatfloor-onboard-latency SOURCES latency_main.cpp
  DEPS flatfloor_onboard_runner flatfloor_log CLI11::CLI11)

# The board's install, where config/systemd/flatfloor-onboard.service looks: the program under the
# prefix (/usr/local by default), the vehicle data, the board's link file and the unit in /etc. A
# staging tree is DESTDIR=TREE cmake --install BUILD (tests/onboard/board_install.sh).
install(TARGETS flatfloor-onboard RUNTIME DESTINATION bin)
install(FILES ${PROJECT_SOURCE_DIR}/config/vehicle.toml ${PROJECT_SOURCE_DIR}/config/board/link.toml
        DESTINATION /etc/flatfloor)
install(FILES ${PROJECT_SOURCE_DIR}/config/systemd/flatfloor-onboard.service
        DESTINATION /etc/systemd/system)
