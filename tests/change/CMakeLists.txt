# Change detection and progress tests (issue 5). Synthetic frames with exact ground truth; simulator-based
# accuracy tests skip themselves when the simulator's scenarios are not available.
add_executable(demoseg_change_tests
  test_diff.cpp
  test_progress.cpp
  test_hull_volume.cpp
  test_simulated.cpp
  test_octomap_reference.cpp
)
target_include_directories(demoseg_change_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR} ${PROJECT_SOURCE_DIR}/tests)
# OctoMap: the reference for the diff's voxel sets (test_octomap_reference.cpp).
target_link_libraries(demoseg_change_tests PRIVATE demoseg_test_main demoseg::core demoseg::sim Catch2::Catch2
                      nlohmann_json::nlohmann_json octomap octomath)
target_compile_definitions(demoseg_change_tests PRIVATE
  DEMOSEG_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  DEMOSEG_SHARED_DATA="${PROJECT_SOURCE_DIR}/../shared/data")
demoseg_set_warnings(demoseg_change_tests)
catch_discover_tests(demoseg_change_tests EXTRA_ARGS --warn NoTests TEST_PREFIX "change: " PROPERTIES LABELS change)

# The tool's diff and progress commands and the measure_demolition example as a user runs them (issue 5,
# items 4, 7 and 8): exit codes, outputs and the messages for bad input. data/mockup30 is in the repository.
set(_ds "${PROJECT_SOURCE_DIR}/data/mockup30")
set(_tool $<TARGET_FILE:demoseg_tool>)
set(_out "${CMAKE_CURRENT_BINARY_DIR}/tool-out")
file(MAKE_DIRECTORY "${_out}")
set(_check ${CMAKE_CURRENT_SOURCE_DIR}/run_and_check.cmake)
set(_fail ${PROJECT_SOURCE_DIR}/tests/expect_failure.cmake)

function(demoseg_change_tool_test name)
  cmake_parse_arguments(T "" "RC" "ARGS;OUT;PRE" ${ARGN})
  set(pre_cmd "")
  set(pre_args "")
  if(T_PRE)
    list(GET T_PRE 0 pre_cmd)
    list(SUBLIST T_PRE 1 -1 pre_args)
    set(pre_cmd "-DPRE_CMD=${pre_cmd}")
  endif()
  # Quoted, so that the lists reach the script whole (an unquoted list would split into arguments).
  add_test(NAME "change tool: ${name}"
           COMMAND ${CMAKE_COMMAND} "-DCMD=${_cmd}" "-DARGS=${T_ARGS}" -DEXPECT_RC=${T_RC} "-DEXPECT_OUT=${T_OUT}"
                   "${pre_cmd}" "-DPRE_ARGS=${pre_args}" -P ${_check})
  set_tests_properties("change tool: ${name}" PROPERTIES LABELS "change;tool")
endfunction()

function(demoseg_change_error_test name rc err)
  add_test(NAME "change tool: ${name}"
           COMMAND ${CMAKE_COMMAND} "-DCMD=${_cmd}" "-DARGS=${ARGN}" -DEXPECT_RC=${rc} "-DEXPECT_ERR=${err}" -P ${_fail})
  set_tests_properties("change tool: ${name}" PROPERTIES LABELS "change;tool")
endfunction()

set(_cmd ${_tool})
demoseg_change_tool_test("diff of two dataset frames writes the JSON and reports the area" RC 0
  ARGS diff ${_ds}:3 ${_ds}:4 --json ${_out}/diff34.json --png ${_out}/diff34.png
  OUT "diff: ok, area" "poses: ground truth" "plane: scene.json")
demoseg_change_tool_test("progress over mockup30 reports every step" RC 0
  ARGS progress ${_ds} --json ${_out}/progress.json --png ${_out}/progress.png --hull none
  OUT "progress: 29 steps" "poses: ground truth")
# A real `demoseg segment --json` output as the poses (frames[k].pose camera k -> camera 0, planes per frame).
demoseg_change_tool_test("diff with --poses from demoseg segment uses the estimated poses and planes" RC 0
  PRE ${_tool} segment ${_ds} --variant odom-refined --frames 5 --json ${_out}/seg5.json
  ARGS diff ${_ds}:3 ${_ds}:4 --poses ${_out}/seg5.json --json ${_out}/diff34_est.json
  OUT "diff: ok, area" "poses: segment json" "plane: segment json")
demoseg_change_error_test("diff of a dataset folder without :INDEX names the fix" 2
  "is a dataset folder; name a frame as" diff ${_ds} ${_ds}:1 --json ${_out}/x.json)
demoseg_change_error_test("diff with --voxel 0 is a parameter error" 2
  "voxel_m = 0 is out of range" diff ${_ds}:0 ${_ds}:1 --json ${_out}/x.json --voxel 0)
demoseg_change_error_test("diff with --alpha -1 is a parameter error" 2
  "alpha_m2 = -1 is out of range" diff ${_ds}:0 ${_ds}:1 --json ${_out}/x.json --alpha -1)
demoseg_change_error_test("diff of two point-cloud files without --aligned refuses" 2
  "no transform between them" diff ${_out}/a.pcd ${_out}/b.pcd --json ${_out}/x.json)
demoseg_change_error_test("diff of a frame the dataset does not have names it" 2
  "frame 99 requested" diff ${_ds}:0 ${_ds}:99 --json ${_out}/x.json)
demoseg_change_error_test("diff with an unknown hull mode lists the known ones" 2
  "is not one of none, convex, concave, both" diff ${_ds}:0 ${_ds}:1 --json ${_out}/x.json --hull spherical)
demoseg_change_error_test("progress of a missing folder names it" 3
  "/nonexistent/dataset: dataset folder does not exist" progress /nonexistent/dataset --json ${_out}/x.json)
demoseg_change_error_test("progress with --voxel -1 is a parameter error" 2
  "voxel_m = -1 is out of range" progress ${_ds} --json ${_out}/x.json --voxel -1)

set(_cmd $<TARGET_FILE:measure_demolition>)
demoseg_change_tool_test("measure_demolition example prints area, volumes and progress" RC 0
  ARGS ${_ds} 3 4 OUT "demolished area:" "volume: convex" "progress:")
demoseg_change_error_test("measure_demolition on a missing folder names it" 1
  "/nonexistent/dataset: dataset folder does not exist" /nonexistent/dataset)
add_test(NAME "change tool: measure_demolition without arguments prints its usage"
         COMMAND ${CMAKE_COMMAND} "-DCMD=$<TARGET_FILE:measure_demolition>" "-DARGS=" -DEXPECT_RC=2
                 "-DEXPECT_ERR=usage: measure_demolition DATASET" -P ${_fail})
set_tests_properties("change tool: measure_demolition without arguments prints its usage" PROPERTIES LABELS "change;tool")
