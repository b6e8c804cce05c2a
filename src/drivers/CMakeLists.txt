add_subdirectory(can)
