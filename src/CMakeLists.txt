# demoseg::core: every module of the library proper (core, io, and later registration, segmentation, change,
# planning, hri, eval). One shared library keeps linking simple for consumers; heavy dependencies that no
# public header needs (OctoMap, CGAL, libpng, nlohmann-json) stay PRIVATE.
add_library(demoseg_core
  core/types.cpp
  core/version.cpp
  io/png.cpp
  io/text.cpp
  io/trajectory.cpp
  io/dataset.cpp
  io/backproject.cpp
  io/cloud_io.cpp
  io/plot.cpp
)
add_library(demoseg::core ALIAS demoseg_core)
set_target_properties(demoseg_core PROPERTIES EXPORT_NAME core OUTPUT_NAME demoseg_core
                      VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR}.${PROJECT_VERSION_MINOR})
target_include_directories(demoseg_core
  PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
         $<BUILD_INTERFACE:${PROJECT_BINARY_DIR}/include>
         $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_include_directories(demoseg_core SYSTEM PUBLIC ${PCL_INCLUDE_DIRS})
target_compile_definitions(demoseg_core PUBLIC ${PCL_DEFINITIONS})
target_link_libraries(demoseg_core
  PUBLIC Eigen3::Eigen pcl_common pcl_io pcl_kdtree pcl_search pcl_filters pcl_features pcl_keypoints
         pcl_registration pcl_sample_consensus pcl_segmentation pcl_octree pcl_surface
  PRIVATE PNG::PNG nlohmann_json::nlohmann_json octomap octomath CGAL::CGAL OpenMP::OpenMP_CXX)
target_compile_features(demoseg_core PUBLIC cxx_std_17)
demoseg_set_warnings(demoseg_core)
install(TARGETS demoseg_core EXPORT demosegTargets
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR} ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
        RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

# Each module folder owns a CMakeLists.txt that adds its sources to demoseg_core with target_sources()
# (registration, segmentation, change, ...) or defines its own library (sim: demoseg::sim, kept out of the
# core's include path and link line).
foreach(module registration segmentation change eval planning robot hri sim autonomy)
  if(EXISTS "${CMAKE_CURRENT_SOURCE_DIR}/${module}/CMakeLists.txt")
    add_subdirectory(${module})
  endif()
endforeach()

if(DEMOSEG_WITH_KINECT)
  add_subdirectory(kinect)  # demoseg::kinect, the optional libfreenect adapter
endif()

if(DEMOSEG_WITH_ROS)
  add_subdirectory(ros)  # demoseg::ros and demoseg_node, the optional ROS 1 adapter (docs/ros.md)
endif()
if(DEMOSEG_WITH_YOUBOT)
  add_subdirectory(youbot)  # demoseg::youbot: the youBot driver's topics (docs/ros.md)
endif()

if(DEMOSEG_BUILD_TOOLS)
  add_subdirectory(tools)
endif()
