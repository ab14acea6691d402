# The closed loop (issue 7, items 2-10): the simulator executing the robot, and `demoseg demolish` on the
# mock-up against ground truth.
add_executable(demoseg_autonomy_tests test_sim_robot.cpp test_demolition.cpp test_designation.cpp test_landmarks.cpp)
target_link_libraries(demoseg_autonomy_tests PRIVATE demoseg_test_main demoseg::autonomy demoseg::sim Catch2::Catch2)
demoseg_set_warnings(demoseg_autonomy_tests)
catch_discover_tests(demoseg_autonomy_tests EXTRA_ARGS --warn NoTests TEST_PREFIX "autonomy: " PROPERTIES LABELS autonomy TIMEOUT 1200)

if(TARGET demoseg_tool)
  add_test(NAME "autonomy tool: demoseg demolish rejects an unknown scenario"
           COMMAND ${CMAKE_COMMAND} "-DCMD=$<TARGET_FILE:demoseg_tool>"
                   "-DARGS=demolish;--scenario;excavation;--out;${CMAKE_CURRENT_BINARY_DIR}/bad_run" -DEXPECT_RC=2
                   "-DEXPECT_ERR=closed loop runs on" -P ${PROJECT_SOURCE_DIR}/tests/expect_failure.cmake)
  set_tests_properties("autonomy tool: demoseg demolish rejects an unknown scenario" PROPERTIES LABELS "autonomy;tool")
endif()
if(TARGET demoseg_tool)
  add_test(NAME "autonomy tool: demoseg demolish --designation needs a walled-in tube"
           COMMAND ${CMAKE_COMMAND} "-DCMD=$<TARGET_FILE:demoseg_tool>"
                   "-DARGS=demolish;--designation;--walled-in;0;--out;${CMAKE_CURRENT_BINARY_DIR}/bad_designation" -DEXPECT_RC=2
                   "-DEXPECT_ERR=no walled-in tube to designate" -P ${PROJECT_SOURCE_DIR}/tests/expect_failure.cmake)
  set_tests_properties("autonomy tool: demoseg demolish --designation needs a walled-in tube" PROPERTIES LABELS "autonomy;tool")
endif()
