# Change detection and progress tests (issue 5). Synthetic frames with exact ground truth; simulator-based
# accuracy tests skip themselves when the simulator's scenarios are not available.
add_executable(demoseg_change_tests
  test_diff.cpp
  test_hull_volume.cpp
  test_simulated.cpp
)
target_include_directories(demoseg_change_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR} ${PROJECT_SOURCE_DIR}/tests)
target_link_libraries(demoseg_change_tests PRIVATE demoseg_test_main demoseg::core demoseg::sim Catch2::Catch2
                      nlohmann_json::nlohmann_json)
target_compile_definitions(demoseg_change_tests PRIVATE
  DEMOSEG_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  DEMOSEG_SHARED_DATA="${PROJECT_SOURCE_DIR}/../shared/data")
demoseg_set_warnings(demoseg_change_tests)
catch_discover_tests(demoseg_change_tests TEST_PREFIX "change: " PROPERTIES LABELS change)
