# Low-level planning tests (issue 7, item 5): OMPL SBL paths against the capsule model, bad queries, the
# benchmark's queries, and determinism across two runs of bench_planning.
add_executable(demoseg_planning_tests test_arm_planner.cpp)
target_include_directories(demoseg_planning_tests PRIVATE ${PROJECT_SOURCE_DIR}/tests)
target_compile_definitions(demoseg_planning_tests PRIVATE DEMOSEG_SHARED_DATA="${PROJECT_SOURCE_DIR}/../shared/data")
target_link_libraries(demoseg_planning_tests PRIVATE demoseg_test_main demoseg::planning demoseg::sim Catch2::Catch2
                      nlohmann_json::nlohmann_json)
if(TARGET bench_planning)
  target_compile_definitions(demoseg_planning_tests PRIVATE DEMOSEG_BENCH_PLANNING_EXE="$<TARGET_FILE:bench_planning>")
  add_dependencies(demoseg_planning_tests bench_planning)
endif()
demoseg_set_warnings(demoseg_planning_tests)
catch_discover_tests(demoseg_planning_tests EXTRA_ARGS --warn NoTests TEST_PREFIX "planning: " PROPERTIES LABELS planning TIMEOUT 600)

# The tool, as a user runs it.
if(TARGET demoseg_tool)
  add_test(NAME "planning tool: demoseg bench --planning runs SBL and RRTConnect on the same queries"
           COMMAND $<TARGET_FILE:demoseg_tool> bench --planning --queries 5)
  set_tests_properties("planning tool: demoseg bench --planning runs SBL and RRTConnect on the same queries"
                       PROPERTIES LABELS "planning;tool" PASS_REGULAR_EXPRESSION "RRTConnect.*bench --planning: 5 queries, SBL 5/5 solved")
  add_test(NAME "planning tool: demoseg bench without a dataset or --planning is a usage error"
           COMMAND ${CMAKE_COMMAND} "-DCMD=$<TARGET_FILE:demoseg_tool>" "-DARGS=bench" -DEXPECT_RC=2
                   "-DEXPECT_ERR=dataset is required" -P ${PROJECT_SOURCE_DIR}/tests/expect_failure.cmake)
  set_tests_properties("planning tool: demoseg bench without a dataset or --planning is a usage error"
                       PROPERTIES LABELS "planning;tool")
endif()
