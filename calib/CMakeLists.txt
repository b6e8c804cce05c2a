# Calibration of TOM-B's gyro and accelerometers from ACE runs (report ch. 4.4;
# docs/calibration.md): the data model, the readers, segmentation and checks, the Ceres fit and
# its outputs, and the ACE plans; flatfloor-calib is its thin main. The simulation of ACE plans on
# the plant models is a library of its own, for the tests and the benchmarks only. Ceres and the
# JSON writer are private: the public headers need neither.
find_package(Ceres REQUIRED)
find_package(nlohmann_json 3 REQUIRED)

flatfloor_library(flatfloor_calib
  SOURCES
    ace_plan.cpp
    csv_reader.cpp
    drive.cpp
    fit.cpp
    log_reader.cpp
    output.cpp
    run.cpp
    segments.cpp
  DEPS flatfloor_onboard flatfloor_config Eigen3::Eigen)
target_link_libraries(flatfloor_calib
  PRIVATE flatfloor_log Ceres::ceres fmt::fmt nlohmann_json::nlohmann_json)

# Debian's Ceres is a static library built without AddressSanitizer, under which Eigen stops
# trusting malloc's alignment and pads its heap blocks itself. One copy of each Eigen template
# survives the link, shared by Ceres' code and ours, so both must allocate alike; ASan's malloc
# aligns to 16 bytes on x86-64 as glibc's does.
if(FLATFLOOR_SANITIZE)
  target_compile_definitions(flatfloor_calib PUBLIC EIGEN_MALLOC_ALREADY_ALIGNED=1)
endif()

flatfloor_library(flatfloor_calib_sim
  SOURCES simulate.cpp
  DEPS flatfloor_calib flatfloor_plant_dynamics flatfloor_plant_sensors)
target_link_libraries(flatfloor_calib_sim PRIVATE fmt::fmt)

flatfloor_executable(flatfloor-calib SOURCES main.cpp DEPS flatfloor_calib flatfloor_log CLI11::CLI11 fmt::fmt)
