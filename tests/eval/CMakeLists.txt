# The PCL reference pipelines (issue 6, item 2) against the exact ground truth of data/mockup30.
add_executable(demoseg_eval_tests test_pcl_pipeline.cpp)
target_link_libraries(demoseg_eval_tests PRIVATE demoseg_test_main demoseg::core Catch2::Catch2)
target_include_directories(demoseg_eval_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_compile_definitions(demoseg_eval_tests PRIVATE DEMOSEG_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
demoseg_set_warnings(demoseg_eval_tests)
catch_discover_tests(demoseg_eval_tests EXTRA_ARGS --warn NoTests TEST_PREFIX "eval:" PROPERTIES LABELS eval TIMEOUT 900)
