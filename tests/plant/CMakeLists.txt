# TOM-B's rigid-body model and the executive's devices over it, against hand-worked figures.
flatfloor_test(test_plant_dynamics SOURCES test_plant_dynamics.cpp DEPS flatfloor_plant_in_process
               LABELS unit)
