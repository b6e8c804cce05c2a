# The calibration: its inputs and checks, the fit on synthetic campaigns (with its outputs, the
# plant log's way in and the command line), and the synthetic-truth acceptance: 50 seeded
# campaigns (docs/calibration.md, "Synthetic truth").
find_package(nlohmann_json 3 REQUIRED)
flatfloor_test(test_calib_inputs SOURCES test_calib_inputs.cpp
               DEPS flatfloor_calib GTest::gmock LABELS unit)
flatfloor_test(test_calib_fit SOURCES test_calib_fit.cpp
               DEPS flatfloor_calib_sim flatfloor_log GTest::gmock fmt::fmt nlohmann_json::nlohmann_json
               LABELS unit)
add_dependencies(test_calib_fit flatfloor-calib)
flatfloor_test(test_calib_truth SOURCES test_calib_truth.cpp DEPS flatfloor_calib_sim fmt::fmt LABELS unit)
