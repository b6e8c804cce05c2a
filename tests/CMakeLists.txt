include(GoogleTest)
add_subdirectory(mainframe)
add_subdirectory(link)
