# demoseg::youbot (issue 10, item 2): generated brics_actuator md5sums, joint clamping, stale odom on a
# loopback master (one process: it starts and stops the master itself; skips with exit 77 without rosmaster).
add_executable(demoseg_youbot_tests test_youbot_ros.cpp)
target_link_libraries(demoseg_youbot_tests PRIVATE demoseg::youbot Catch2::Catch2)
target_compile_definitions(demoseg_youbot_tests PRIVATE DEMOSEG_ROSMASTER="${DEMOSEG_ROSMASTER}")
demoseg_set_warnings(demoseg_youbot_tests)
add_test(NAME "youbot: brics_actuator md5sums, joint clamping, stale odom stops the base (loopback master)"
         COMMAND demoseg_youbot_tests)
set_tests_properties("youbot: brics_actuator md5sums, joint clamping, stale odom stops the base (loopback master)"
                     PROPERTIES LABELS "ros;youbot;loopback" TIMEOUT 120 SKIP_RETURN_CODE 77 RUN_SERIAL TRUE)
