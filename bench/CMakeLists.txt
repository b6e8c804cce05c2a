# Benchmarks: Google Benchmark programs (build/bin/bench_*), run by hand; never by the tests.
flatfloor_executable(bench_omm SOURCES bench_omm.cpp DEPS flatfloor_mainframe benchmark::benchmark)
flatfloor_executable(bench_link SOURCES bench_link.cpp DEPS flatfloor_link benchmark::benchmark)
target_link_libraries(bench_link PRIVATE util)
flatfloor_executable(bench_onboard SOURCES bench_onboard.cpp DEPS flatfloor_onboard benchmark::benchmark)
target_include_directories(bench_onboard PRIVATE ${PROJECT_SOURCE_DIR}/tests/onboard)
flatfloor_executable(bench_drivers SOURCES bench_drivers.cpp DEPS flatfloor_drivers flatfloor_plant_nodes benchmark::benchmark)
flatfloor_executable(bench_log SOURCES bench_log.cpp DEPS flatfloor_log benchmark::benchmark)
