# Software plot rendering (io/plot.hpp): pixel-exact checks of the axis mapping, text boxes, NaN gaps and
# clipping, plus PNG round trips. No data files needed.
add_executable(demoseg_plot_tests
  test_plot.cpp
)
target_include_directories(demoseg_plot_tests PRIVATE ${PROJECT_SOURCE_DIR}/tests)
target_link_libraries(demoseg_plot_tests PRIVATE demoseg_test_main demoseg::core Catch2::Catch2)
target_compile_definitions(demoseg_plot_tests PRIVATE
  DEMOSEG_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  DEMOSEG_SHARED_DATA="${PROJECT_SOURCE_DIR}/../shared/data")
demoseg_set_warnings(demoseg_plot_tests)
catch_discover_tests(demoseg_plot_tests EXTRA_ARGS --warn NoTests TEST_PREFIX "plot: " PROPERTIES LABELS unit)
