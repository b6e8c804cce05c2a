flatfloor_test(test_config SOURCES test_config.cpp DEPS flatfloor_mainframe GTest::gmock LABELS unit)
flatfloor_test(test_svx SOURCES test_svx.cpp DEPS flatfloor_mainframe LABELS unit)
flatfloor_test(test_svx_csv SOURCES test_svx_csv.cpp DEPS flatfloor_mainframe LABELS unit)
flatfloor_test(test_tables_svx SOURCES test_tables_svx.cpp DEPS flatfloor_mainframe LABELS golden unit)
flatfloor_test(test_omm_tables SOURCES test_omm_tables.cpp DEPS flatfloor_mainframe LABELS golden unit)
flatfloor_test(test_mainframe_cli SOURCES test_mainframe_cli.cpp DEPS flatfloor_mainframe GTest::gmock LABELS unit)
add_dependencies(test_mainframe_cli flatfloor-mainframe)
flatfloor_test(test_omm SOURCES test_omm.cpp DEPS flatfloor_mainframe LABELS unit)
# Not "unit": the sanitizers own malloc, so the count only works in the plain build.
flatfloor_test(test_omm_alloc SOURCES test_omm_alloc.cpp DEPS flatfloor_mainframe LABELS alloc)
flatfloor_test(test_hand_controller SOURCES test_hand_controller.cpp DEPS flatfloor_mainframe GTest::gmock LABELS unit)
flatfloor_test(test_command_sequence SOURCES test_command_sequence.cpp
  DEPS flatfloor_mainframe_run GTest::gmock LABELS unit)
flatfloor_test(test_hand_scripts SOURCES test_hand_scripts.cpp DEPS flatfloor_mainframe LABELS golden unit)
# The real binary on a pty pair, this test as TOM-B (and as the plant, in lockstep).
flatfloor_test(test_mainframe_run SOURCES test_mainframe_run.cpp
  DEPS flatfloor_mainframe flatfloor_link flatfloor_log flatfloor_lockstep GTest::gmock fmt::fmt util
  LABELS unit)
add_dependencies(test_mainframe_run flatfloor-mainframe)
