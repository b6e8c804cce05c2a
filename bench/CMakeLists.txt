# Benchmarks: Google Benchmark programs, run by hand or by tools/bench.sh; never by the tests.
flatfloor_executable(bench_omm SOURCES bench_omm.cpp DEPS flatfloor_mainframe benchmark::benchmark)
flatfloor_executable(bench_link SOURCES bench_link.cpp DEPS flatfloor_link benchmark::benchmark)
target_link_libraries(bench_link PRIVATE util)
