# youBot model tests (issue 7, item 1): kinematics against the URDF's geometry and brute-force sampling,
# collision geometry against dense sampling, the Kinect mount against the simulator's.
add_executable(demoseg_robot_tests test_youbot.cpp)
target_link_libraries(demoseg_robot_tests PRIVATE demoseg_test_main demoseg::core demoseg::sim Catch2::Catch2)
demoseg_set_warnings(demoseg_robot_tests)
catch_discover_tests(demoseg_robot_tests EXTRA_ARGS --warn NoTests TEST_PREFIX "robot: " PROPERTIES LABELS robot)
