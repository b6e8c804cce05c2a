# TOM-B's rigid-body model on the flat floor (the plant issue's dynamics, written first for the
# executive's closed-loop test), and the executive's device interfaces over it in one process.
flatfloor_library(flatfloor_plant_dynamics
  SOURCES dynamics.cpp
  DEPS Eigen3::Eigen)
flatfloor_library(flatfloor_plant_in_process
  SOURCES in_process_devices.cpp
  DEPS flatfloor_plant_dynamics flatfloor_plant_sensors flatfloor_onboard)
