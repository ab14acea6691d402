add_executable(demoseg_tool
  demoseg/main.cpp
  demoseg/cmd_info.cpp
  demoseg/cmd_segment.cpp
  demoseg/cmd_bench.cpp
  demoseg/cmd_simulate.cpp
  demoseg/cmd_diff.cpp
  demoseg/cmd_progress.cpp
)
set_target_properties(demoseg_tool PROPERTIES OUTPUT_NAME demoseg RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
target_link_libraries(demoseg_tool PRIVATE demoseg::core CLI11::CLI11 nlohmann_json::nlohmann_json)
target_link_libraries(demoseg_tool PRIVATE demoseg::sim)
# `demoseg bench --planning` (issue 7): the arm-planning benchmark.
target_sources(demoseg_tool PRIVATE demoseg/cmd_bench_planning.cpp)
target_link_libraries(demoseg_tool PRIVATE demoseg::planning)
# `demoseg designate` (issue 8): laser designation.
target_sources(demoseg_tool PRIVATE demoseg/cmd_designate.cpp)
target_link_libraries(demoseg_tool PRIVATE demoseg::hri)
# `demoseg demolish` (issue 7): the closed loop.
target_sources(demoseg_tool PRIVATE demoseg/cmd_demolish.cpp)
target_link_libraries(demoseg_tool PRIVATE demoseg::autonomy)
if(TARGET demoseg::kinect)
  target_sources(demoseg_tool PRIVATE demoseg/cmd_kinect.cpp)
  target_link_libraries(demoseg_tool PRIVATE demoseg::kinect)
else()
  target_sources(demoseg_tool PRIVATE demoseg/cmd_kinect_off.cpp)
endif()
# `demoseg export-rosbag` (issue 10): the ROS 1 bag exporter of demoseg::ros.
if(TARGET demoseg::ros)
  target_sources(demoseg_tool PRIVATE demoseg/cmd_rosbag.cpp)
  target_link_libraries(demoseg_tool PRIVATE demoseg::ros)
else()
  target_sources(demoseg_tool PRIVATE demoseg/cmd_rosbag_off.cpp)
endif()
demoseg_set_warnings(demoseg_tool)
install(TARGETS demoseg_tool EXPORT demosegTargets RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
