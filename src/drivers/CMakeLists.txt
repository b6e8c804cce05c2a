add_subdirectory(can)
add_subdirectory(protocol)
add_subdirectory(devices)
add_subdirectory(tools)
