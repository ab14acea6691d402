include(Catch)
# Every catch_discover_tests() passes --warn NoTests: a test whose name the discovery mangled (CMake splits
# a name at ';') then fails instead of passing with "No test cases matched".
add_library(demoseg_test_main OBJECT test_main.cpp)
target_link_libraries(demoseg_test_main PUBLIC Catch2::Catch2)

add_executable(demoseg_tests
  test_types.cpp
  test_png.cpp
  test_trajectory.cpp
  test_dataset.cpp
  test_cloud_io.cpp
  test_fuzz_regressions.cpp
)
target_link_libraries(demoseg_tests PRIVATE demoseg_test_main demoseg::core Catch2::Catch2)
target_compile_definitions(demoseg_tests PRIVATE
  DEMOSEG_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  DEMOSEG_SHARED_DATA="${PROJECT_SOURCE_DIR}/../shared/data")
demoseg_set_warnings(demoseg_tests)
catch_discover_tests(demoseg_tests EXTRA_ARGS --warn NoTests TEST_PREFIX "unit: " PROPERTIES LABELS unit)

include(${CMAKE_CURRENT_SOURCE_DIR}/ToolTests.cmake)

# Module test folders define their own Catch2 executables (linking demoseg_test_main) and tests.
foreach(module registration segmentation change eval planning robot hri sim io_plot autonomy reliability)
  if(EXISTS "${CMAKE_CURRENT_SOURCE_DIR}/${module}/CMakeLists.txt")
    add_subdirectory(${module})
  endif()
endforeach()
if(DEMOSEG_HAVE_SERVE)
  add_subdirectory(serve)  # demoseg serve: HTTP contract and the page in headless chromium
else()
  message(STATUS "demoseg: skipping tests/serve (demoseg serve is not built: no cpp-httplib)")
endif()
if(TARGET demoseg::kinect)
  add_subdirectory(kinect)  # the optional Kinect adapter and its fakenect replays
endif()
if(TARGET demoseg::ros)
  add_subdirectory(ros)  # the optional ROS 1 adapter: rosbag replays and a loopback master
endif()
if(TARGET demoseg::youbot)
  add_subdirectory(youbot)  # the youBot driver's topics on a loopback master
endif()
