add_library(flatfloor_types INTERFACE)
target_include_directories(flatfloor_types INTERFACE ${PROJECT_SOURCE_DIR}/include)
target_link_libraries(flatfloor_types INTERFACE Eigen3::Eigen)

add_subdirectory(mainframe)
add_subdirectory(drivers)
add_subdirectory(link)
