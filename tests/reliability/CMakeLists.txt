# Reliability (issue 11): the propagator under injected sensor and odometry faults, against the simulator's
# ground truth (docs/reliability.md).
add_executable(demoseg_reliability_tests
  test_faults.cpp
)
target_link_libraries(demoseg_reliability_tests PRIVATE demoseg_test_main demoseg::core demoseg::sim Catch2::Catch2)
target_include_directories(demoseg_reliability_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(demoseg_reliability_tests PRIVATE DEMOSEG_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
demoseg_set_warnings(demoseg_reliability_tests)
catch_discover_tests(demoseg_reliability_tests EXTRA_ARGS --warn NoTests TEST_PREFIX "reliability:" PROPERTIES LABELS reliability TIMEOUT 900)

# The soak's CI version (item 2): 2,000 frames of the looped mock-up sequences through the propagator and the
# diff; fails on resident-memory growth of 5 MB or more after frame 1,000, on a lost frame the ground truth
# says was trackable, or on a wrong plane reported as good. Time is printed, never asserted.
if(TARGET bench_soak)
  add_test(NAME "reliability:soak: 2000 frames with flat memory and no trackable frame lost"
           COMMAND bench_soak --frames 2000 --warmup 1000 --max-growth-mb 5 --check
                   --work ${CMAKE_CURRENT_BINARY_DIR}/soak-work)
  set_tests_properties("reliability:soak: 2000 frames with flat memory and no trackable frame lost" PROPERTIES
                       LABELS "reliability;soak" TIMEOUT 3600)
endif()
