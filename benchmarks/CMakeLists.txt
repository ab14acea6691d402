# Benchmark executables (speed and memory are measured here, never in timed tests).

# Change detection speed (issue 5, item 6).
add_executable(bench_change bench_change.cpp)
target_include_directories(bench_change PRIVATE ${PROJECT_SOURCE_DIR}/tests/change)
target_link_libraries(bench_change PRIVATE demoseg::core)
demoseg_set_warnings(bench_change)
