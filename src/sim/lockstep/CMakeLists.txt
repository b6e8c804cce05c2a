# The lockstep protocol between the simulation's processes (include/flatfloor/sim/lockstep.hpp).
flatfloor_library(flatfloor_lockstep SOURCES lockstep.cpp)
