# demoseg::ros (issue 10, docs/ros.md). Without a master: the rosbag of data/mockup30 through the node's
# processor against the library, and bad input. With a loopback master (rosmaster on 127.0.0.1 and a free
# port, started and stopped by the test itself): demoseg_node as a process. Label `ros`.
set(_defs DEMOSEG_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

add_executable(demoseg_ros_tests test_ros_bag.cpp test_ros_designation.cpp)
target_link_libraries(demoseg_ros_tests PRIVATE demoseg_test_main demoseg::ros demoseg::sim Catch2::Catch2
                      nlohmann_json::nlohmann_json)
target_compile_definitions(demoseg_ros_tests PRIVATE ${_defs})
demoseg_set_warnings(demoseg_ros_tests)
# 900 s: the designation episode (450 frames through the propagator and the designator) takes 34 s in
# Release and several times that under ASan.
catch_discover_tests(demoseg_ros_tests EXTRA_ARGS --warn NoTests TEST_PREFIX "ros: " PROPERTIES LABELS ros TIMEOUT 900)

# One process for the loopback cases: they share one master and one node, in order (the last stops the master).
add_executable(demoseg_ros_loopback_tests test_ros_loopback.cpp)
target_link_libraries(demoseg_ros_loopback_tests PRIVATE demoseg::ros Catch2::Catch2 nlohmann_json::nlohmann_json)
target_compile_definitions(demoseg_ros_loopback_tests PRIVATE ${_defs} DEMOSEG_NODE="$<TARGET_FILE:demoseg_node>"
                           DEMOSEG_ROSMASTER="${DEMOSEG_ROSMASTER}")
demoseg_set_warnings(demoseg_ros_loopback_tests)
add_dependencies(demoseg_ros_loopback_tests demoseg_node)
add_test(NAME "ros: loopback master: demoseg_node's planes, labels, dropped frames, bad input, master loss"
         COMMAND demoseg_ros_loopback_tests)
set_tests_properties("ros: loopback master: demoseg_node's planes, labels, dropped frames, bad input, master loss"
                     PROPERTIES LABELS "ros;loopback" TIMEOUT 300 SKIP_RETURN_CODE 77 RUN_SERIAL TRUE)

# `demoseg demolish --ros` against demoseg_sim_youbot (issue 10, item 3): a master, the simulated youBot and
# the tool, all started and stopped by the test. Not under the sanitizers (label soak, which the ASan pass
# leaves out): it runs in wall-clock time, and the arm's state-by-state checks under ASan would take most of
# an hour; the Release pass runs it.
if(TARGET demoseg_sim_youbot AND TARGET demoseg_tool)
  add_executable(demoseg_ros_demolish_tests test_ros_demolish.cpp)
  target_link_libraries(demoseg_ros_demolish_tests PRIVATE Catch2::Catch2 nlohmann_json::nlohmann_json)
  target_compile_definitions(demoseg_ros_demolish_tests PRIVATE DEMOSEG_TOOL="$<TARGET_FILE:demoseg_tool>"
                             DEMOSEG_SIM_YOUBOT="$<TARGET_FILE:demoseg_sim_youbot>" DEMOSEG_ROSMASTER="${DEMOSEG_ROSMASTER}")
  demoseg_set_warnings(demoseg_ros_demolish_tests)
  add_dependencies(demoseg_ros_demolish_tests demoseg_sim_youbot demoseg_tool)
  add_test(NAME "ros: demolish --ros on the simulated youBot reaches the targets of the run without ROS (seed 1)"
           COMMAND demoseg_ros_demolish_tests)
  set_tests_properties("ros: demolish --ros on the simulated youBot reaches the targets of the run without ROS (seed 1)"
                       PROPERTIES LABELS "ros;loopback;soak" TIMEOUT 1800 SKIP_RETURN_CODE 77 RUN_SERIAL TRUE)
endif()

# The tool's export-rosbag as a user runs it.
set(_tool $<TARGET_FILE:demoseg_tool>)
set(_scratch ${CMAKE_CURRENT_BINARY_DIR}/ros-scratch)
file(MAKE_DIRECTORY ${_scratch})
add_test(NAME "ros: tool: export-rosbag writes 3 frames of mockup30"
         COMMAND ${_tool} export-rosbag ${PROJECT_SOURCE_DIR}/data/mockup30 --frames 3 --out ${_scratch}/three.bag)
set_tests_properties("ros: tool: export-rosbag writes 3 frames of mockup30" PROPERTIES LABELS "ros;tool"
                     PASS_REGULAR_EXPRESSION "export-rosbag: 3 frames of .*camera/depth_registered/points")
add_test(NAME "ros: tool: export-rosbag of a missing dataset is an input error"
         COMMAND ${CMAKE_COMMAND} -DCMD=${_tool} "-DARGS=export-rosbag;/nonexistent/dataset;--out;${_scratch}/x.bag"
                 -DEXPECT_RC=3 "-DEXPECT_ERR=/nonexistent/dataset" -P ${PROJECT_SOURCE_DIR}/tests/expect_failure.cmake)
add_test(NAME "ros: tool: export-rosbag to an unwritable path is an output error"
         COMMAND ${CMAKE_COMMAND} -DCMD=${_tool}
                 "-DARGS=export-rosbag;${PROJECT_SOURCE_DIR}/data/mockup30;--frames;1;--out;/nonexistent/dir/x.bag"
                 -DEXPECT_RC=7 "-DEXPECT_ERR=/nonexistent/dir/x.bag: cannot create the bag"
                 -P ${PROJECT_SOURCE_DIR}/tests/expect_failure.cmake)
set_tests_properties("ros: tool: export-rosbag of a missing dataset is an input error"
                     "ros: tool: export-rosbag to an unwritable path is an output error" PROPERTIES LABELS "ros;tool")

# demolish --ros as a user runs it wrong: no master, and the simulator's wall options (the wall is the camera's).
if(TARGET demoseg_sim_youbot AND TARGET demoseg_tool)
  add_test(NAME "ros: tool: demolish --ros without a ROS master is a device error"
           COMMAND ${CMAKE_COMMAND} -DCMD=${_tool} "-DARGS=demolish;--ros;--out;${_scratch}/no-master" -DEXPECT_RC=6
                   "-DEXPECT_ERR=no ROS master at http://127.0.0.1:9" -P ${PROJECT_SOURCE_DIR}/tests/expect_failure.cmake)
  set_tests_properties("ros: tool: demolish --ros without a ROS master is a device error" PROPERTIES LABELS "ros;tool"
                       ENVIRONMENT "ROS_MASTER_URI=http://127.0.0.1:9;ROS_IP=127.0.0.1;ROS_LOG_DIR=${_scratch};ROS_HOME=${_scratch}")
  add_test(NAME "ros: tool: demolish --ros refuses the simulator's wall options"
           COMMAND ${CMAKE_COMMAND} -DCMD=${_tool} "-DARGS=demolish;--ros;--wall-width;0.5;--out;${_scratch}/wall"
                   -DEXPECT_RC=2 "-DEXPECT_ERR=--wall-width excludes --ros" -P ${PROJECT_SOURCE_DIR}/tests/expect_failure.cmake)
  set_tests_properties("ros: tool: demolish --ros refuses the simulator's wall options" PROPERTIES LABELS "ros;tool")
endif()

# launch/demoseg_node.launch through roslaunch (python3-roslaunch) on a loopback master: the node comes up
# with its parameters and topics, and Ctrl-C stops it. Skipped (77) without roslaunch.
add_test(NAME "ros: roslaunch demoseg_node.launch starts the node with its parameters and stops it"
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/check_launch.sh $<TARGET_FILE:demoseg_node> ${PROJECT_SOURCE_DIR}/launch
                 ${CMAKE_CURRENT_BINARY_DIR}/launch-scratch)
set_tests_properties("ros: roslaunch demoseg_node.launch starts the node with its parameters and stops it" PROPERTIES
                     LABELS "ros;loopback" TIMEOUT 120 SKIP_RETURN_CODE 77 RUN_SERIAL TRUE PASS_REGULAR_EXPRESSION "check_launch: ok")
