# Tests of the `demoseg` tool as a user runs it: exit codes and messages.
set(_tool $<TARGET_FILE:demoseg_tool>)
add_test(NAME "tool: --version prints the version" COMMAND ${_tool} --version)
set_tests_properties("tool: --version prints the version" PROPERTIES LABELS tool
                     PASS_REGULAR_EXPRESSION "demoseg ${PROJECT_VERSION}")
add_test(NAME "tool: info --help describes the subcommand" COMMAND ${_tool} info --help)
set_tests_properties("tool: info --help describes the subcommand" PROPERTIES LABELS tool
                     PASS_REGULAR_EXPRESSION "dataset folder")
add_test(NAME "tool: no subcommand is a usage error" COMMAND ${_tool})
set_tests_properties("tool: no subcommand is a usage error" PROPERTIES LABELS tool WILL_FAIL TRUE)
add_test(NAME "tool: info on a missing folder exits non-zero naming it"
         COMMAND ${CMAKE_COMMAND} -DCMD=${_tool} "-DARGS=info;/nonexistent/dataset"
                 -DEXPECT_RC=3 "-DEXPECT_ERR=/nonexistent/dataset: no such file"
                 -P ${CMAKE_CURRENT_SOURCE_DIR}/expect_failure.cmake)
set_tests_properties("tool: info on a missing folder exits non-zero naming it" PROPERTIES LABELS tool)

# The exit-code table of docs/tool.md, walked row by row: each code provoked by a real bad invocation, with
# the message naming the file or option and the cause (src/tools/demoseg/exit_codes.hpp). Not provoked here:
# 1 (a demoseg::Error of no specific kind), 4 (demolish's incomplete task) and 70 (a bug).
set(_bad ${CMAKE_CURRENT_BINARY_DIR}/tool-bad-inputs)
file(MAKE_DIRECTORY ${_bad}/bad-camera/depth)
file(WRITE ${_bad}/bad-camera/camera.json "{\"width\": 640, \"height\": 480, \"fx\": 1e400}")
file(WRITE ${_bad}/bad.pcd "DATA ascii\n")
function(demoseg_exit_code_test code name args err)
  add_test(NAME "tool: exit ${code}: ${name}"
           COMMAND ${CMAKE_COMMAND} -DCMD=${_tool} "-DARGS=${args}" -DEXPECT_RC=${code} "-DEXPECT_ERR=${err}"
                   -P ${CMAKE_CURRENT_SOURCE_DIR}/expect_failure.cmake)
  set_tests_properties("tool: exit ${code}: ${name}" PROPERTIES LABELS "tool;exit-codes")
endfunction()
demoseg_exit_code_test(2 "no subcommand" "" "A subcommand is required")
demoseg_exit_code_test(2 "an unknown option (CLI11 105)" "info;--bogus" "--bogus")
demoseg_exit_code_test(2 "a missing required argument (CLI11 106)" "bench" "dataset is required")
demoseg_exit_code_test(2 "a value outside its choices (CLI11 105)" "segment;${PROJECT_SOURCE_DIR}/data/mockup30;--variant;magic"
                       "--variant: magic not in")
demoseg_exit_code_test(2 "an option value out of its domain (ParameterError)" "simulate;--frames;0;--out;${_bad}/sim"
                       "simulate: error: frames must be > 0, got 0")
demoseg_exit_code_test(2 "a pusher offset out of its range (CLI11 check)" "demolish;--tool-offset;-0.1;--out;${_bad}/dm"
                       "--tool-offset: Value -0.1 not in range")
demoseg_exit_code_test(2 "a pusher offset that is not a number (ParameterError)"
                       "demolish;--tool-offset;nan;--out;${_bad}/dm" "tool.offset_m must be in [0, 0.5) m")
demoseg_exit_code_test(2 "a camera tilt range beyond the motor's (CLI11 check)"
                       "demolish;--camera-tilt-max;50;--out;${_bad}/dm" "--camera-tilt-max: Value 50 not in range")
demoseg_exit_code_test(2 "a tilt view margin out of its range (CLI11 check)"
                       "demolish;--tilt-view-margin;500;--out;${_bad}/dm" "--tilt-view-margin: Value 500 not in range")
demoseg_exit_code_test(2 "a camera tilt range with --ros (the robot's own)"
                       "demolish;--ros;--camera-tilt-max;27;--out;${_bad}/dm" "--camera-tilt-max excludes --ros")
demoseg_exit_code_test(3 "a missing input" "info;/nonexistent/dataset" "/nonexistent/dataset: no such file")
demoseg_exit_code_test(3 "a malformed camera.json" "info;${_bad}/bad-camera"
                       "bad-camera/camera.json: malformed JSON")
demoseg_exit_code_test(3 "a PCD file PCL would crash on" "info;${_bad}/bad.pcd" "bad.pcd: PCD header has no FIELDS line")
demoseg_exit_code_test(5 "a cloud with no wall to start tracking from (DataError)"
                       "segment;--cloud;${PROJECT_SOURCE_DIR}/tests/segmentation/noise_cloud.pcd" "no dominant plane")
# A folder inside a regular file can never be created, even by root.
demoseg_exit_code_test(7 "an output folder that cannot be created"
                       "simulate;--frames;1;--out;${CMAKE_CURRENT_SOURCE_DIR}/CMakeLists.txt/out"
                       "CMakeLists.txt/out: cannot create dataset folder")
if(TARGET demoseg::kinect)
  demoseg_exit_code_test(6 "no Kinect attached (DeviceError)" "segment;--kinect" "no Kinect found")
endif()
if(EXISTS "${PROJECT_SOURCE_DIR}/../shared/data/pcl-sac-plane/sac_plane_test.pcd")
  add_test(NAME "tool: info summarizes a real PCD"
           COMMAND ${_tool} info "${PROJECT_SOURCE_DIR}/../shared/data/pcl-sac-plane/sac_plane_test.pcd")
  set_tests_properties("tool: info summarizes a real PCD" PROPERTIES LABELS tool
                       PASS_REGULAR_EXPRESSION "3283 finite points")
endif()

# Install into a temporary prefix, then build and run examples/consumer against it as an outside project.
add_test(NAME "install: an external project finds demoseg with find_package and links demoseg::core"
         COMMAND ${CMAKE_COMMAND} -DBUILD_DIR=${PROJECT_BINARY_DIR} -DSOURCE_DIR=${PROJECT_SOURCE_DIR}
                 -DWORK_DIR=${PROJECT_BINARY_DIR}/install-test -DGENERATOR=${CMAKE_GENERATOR}
                 "-DCONSUMER_FLAGS=$<$<BOOL:${DEMOSEG_SANITIZE}>:-fsanitize=address$<COMMA>undefined>"
                 "-DWITH_KINECT=${DEMOSEG_WITH_KINECT}"
                 -P ${CMAKE_CURRENT_SOURCE_DIR}/install_consumer.cmake)
set_tests_properties("install: an external project finds demoseg with find_package and links demoseg::core"
                     PROPERTIES LABELS install TIMEOUT 900 PASS_REGULAR_EXPRESSION "consumer: ok")
