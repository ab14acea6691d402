# The propagator against the simulator's exact ground truth, the paper's targets, real scans and faults.
add_executable(demoseg_segmentation_tests
  test_primitives.cpp
  test_wall_plane.cpp
  test_registration.cpp
  test_propagator_mockup.cpp
  test_robustness.cpp
  test_real_scans.cpp
  test_preprocess.cpp
  test_classify.cpp
)
target_link_libraries(demoseg_segmentation_tests PRIVATE demoseg_test_main demoseg::core demoseg::sim Catch2::Catch2)
target_include_directories(demoseg_segmentation_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_compile_definitions(demoseg_segmentation_tests PRIVATE
  DEMOSEG_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  DEMOSEG_SHARED_DATA="${PROJECT_SOURCE_DIR}/../shared/data")
demoseg_set_warnings(demoseg_segmentation_tests)
catch_discover_tests(demoseg_segmentation_tests EXTRA_ARGS --warn NoTests TEST_PREFIX "segmentation:" PROPERTIES LABELS segmentation TIMEOUT 900)

set(_tool $<TARGET_FILE:demoseg_tool>)
set(_scratch ${CMAKE_CURRENT_BINARY_DIR}/tool-scratch)
add_test(NAME "segmentation:tool: segment writes the contract JSON and one labels PNG per frame"
         COMMAND ${CMAKE_COMMAND} -DTOOL=${_tool} -DDATASET=${PROJECT_SOURCE_DIR}/data/mockup30 -DOUT=${_scratch}/seg
                 -P ${CMAKE_CURRENT_SOURCE_DIR}/check_segment_tool.cmake)
set_tests_properties("segmentation:tool: segment writes the contract JSON and one labels PNG per frame"
                     PROPERTIES LABELS "segmentation;tool" TIMEOUT 600)
add_test(NAME "segmentation:tool: an unknown variant is a usage error naming the choices"
         COMMAND ${CMAKE_COMMAND} -DCMD=${_tool} "-DARGS=segment;${PROJECT_SOURCE_DIR}/data/mockup30;--variant;magic"
                 -DEXPECT_RC=2 "-DEXPECT_ERR=odom-refined" -P ${PROJECT_SOURCE_DIR}/tests/expect_failure.cmake)
set_tests_properties("segmentation:tool: an unknown variant is a usage error naming the choices" PROPERTIES LABELS "segmentation;tool")
add_test(NAME "segmentation:tool: a cloud with no wall is an error, not a wrong plane"
         COMMAND ${CMAKE_COMMAND} -DCMD=${_tool} "-DARGS=segment;--cloud;${CMAKE_CURRENT_SOURCE_DIR}/noise_cloud.pcd"
                 -DEXPECT_RC=5 "-DEXPECT_ERR=no dominant plane" -P ${PROJECT_SOURCE_DIR}/tests/expect_failure.cmake)
set_tests_properties("segmentation:tool: a cloud with no wall is an error, not a wrong plane" PROPERTIES LABELS "segmentation;tool")
if(TARGET segment_sequence)
  add_test(NAME "segmentation:example: segment_sequence runs on data/mockup30"
           COMMAND segment_sequence ${PROJECT_SOURCE_DIR}/data/mockup30)
  set_tests_properties("segmentation:example: segment_sequence runs on data/mockup30" PROPERTIES
                       LABELS "segmentation;example" TIMEOUT 600 PASS_REGULAR_EXPRESSION "segment_sequence: 30 frames, 0 lost")
endif()
