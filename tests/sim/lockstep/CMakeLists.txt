flatfloor_test(test_lockstep SOURCES test_lockstep.cpp DEPS flatfloor_lockstep LABELS unit)
