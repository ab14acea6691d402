# demoseg::ros (issue 10, docs/ros.md): the ROS 1 side of the library (message conversion, the per-cloud
# processor the node runs, the rosbag exporter) and demoseg_node. Its own library, so that nothing in
# demoseg::core can include ROS. The ROS libraries come from cmake/DemosegRos.cmake (pkg-config).
add_library(demoseg_ros
  depth_cloud.cpp
  frame_processor.cpp
  rosbag_export.cpp
)
add_library(demoseg::ros ALIAS demoseg_ros)
set_target_properties(demoseg_ros PROPERTIES EXPORT_NAME ros OUTPUT_NAME demoseg_ros
                      VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR}.${PROJECT_VERSION_MINOR})
target_link_libraries(demoseg_ros PUBLIC demoseg::core demoseg::hri demoseg_ros_deps PRIVATE nlohmann_json::nlohmann_json)
target_compile_features(demoseg_ros PUBLIC cxx_std_17)
demoseg_set_warnings(demoseg_ros)

add_executable(demoseg_node node_main.cpp node_params.cpp)
target_link_libraries(demoseg_node PRIVATE demoseg::ros)
set_target_properties(demoseg_node PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
demoseg_set_warnings(demoseg_node)

# Not exported in demosegTargets: demoseg_ros_deps is a build-tree interface of absolute paths. The node
# and the library install beside the tool; a consumer's own ROS package links ROS itself.
install(TARGETS demoseg_ros demoseg_node
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR} ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
        RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
# The launch file and the package manifest roslaunch needs (docs/ros.md, "On a real youBot", step 4).
install(FILES ${PROJECT_SOURCE_DIR}/launch/demoseg_node.launch ${PROJECT_SOURCE_DIR}/launch/package.xml
        DESTINATION ${CMAKE_INSTALL_DATADIR}/demoseg/launch)
