flatfloor_test(test_log SOURCES test_log.cpp DEPS flatfloor_log flatfloor_link LABELS unit)
flatfloor_test(test_log_queue SOURCES test_log_queue.cpp DEPS flatfloor_log LABELS unit)
flatfloor_test(test_log_csv SOURCES test_log_csv.cpp DEPS flatfloor_log flatfloor_link LABELS unit)
# Counting allocations replaces the global operator new, which the sanitizers own.
if(NOT FLATFLOOR_SANITIZE)
  flatfloor_test(test_log_alloc SOURCES test_log_alloc.cpp DEPS flatfloor_log LABELS alloc)
endif()
# tools/plot_run.py is a host tool (python3-matplotlib); the vehicle's build has no use for it.
if(NOT FLATFLOOR_ONBOARD_ONLY)
  flatfloor_test(test_plot_run SOURCES test_plot_run.cpp DEPS flatfloor_log LABELS unit)
endif()
flatfloor_test(test_output SOURCES test_output.cpp DEPS flatfloor_log GTest::gmock LABELS unit)
