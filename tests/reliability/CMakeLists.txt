# Reliability (issue 11): the propagator under injected sensor and odometry faults, against the simulator's
# ground truth (docs/reliability.md).
add_executable(demoseg_reliability_tests
  test_faults.cpp
)
target_link_libraries(demoseg_reliability_tests PRIVATE demoseg_test_main demoseg::core demoseg::sim Catch2::Catch2)
target_include_directories(demoseg_reliability_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(demoseg_reliability_tests PRIVATE DEMOSEG_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
demoseg_set_warnings(demoseg_reliability_tests)
catch_discover_tests(demoseg_reliability_tests TEST_PREFIX "reliability:" PROPERTIES LABELS reliability TIMEOUT 900)

