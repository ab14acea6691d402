# ROS 1 (Debian 12's Noetic-era packages, roscpp 1.15) for the optional demoseg::ros targets, through
# pkg-config in plain CMake: no catkin, no ament. Defines DEMOSEG_ROS_FOUND and, when found, the INTERFACE
# target demoseg_ros_deps. Debian traps (measured here):
# - rosbag.pc / rosbag_storage.pc require `pluginlib`, which has no .pc: Debian's pluginlib is the ament one
#   (5.2.1) with headers one level down (/usr/include/pluginlib/pluginlib/...), and so are class_loader,
#   rcutils, rcpputils and ament_index_cpp. rosbag_storage is therefore linked by name with those paths.
# - pcl_conversions.pc lists every VTK library PCL was built with; its header is all we need (the core
#   already has PCL's include path), so that module is not used.
include_guard(GLOBAL)
find_package(PkgConfig QUIET)
set(DEMOSEG_ROS_FOUND FALSE)
set(DEMOSEG_ROS_MISSING "")
if(PKG_CONFIG_FOUND)
  pkg_check_modules(DEMOSEG_ROS_PC QUIET roscpp rosconsole roscpp_serialization rostime std_msgs geometry_msgs
                    sensor_msgs nav_msgs visualization_msgs tf2 tf2_ros tf2_msgs roslz4)
  if(NOT DEMOSEG_ROS_PC_FOUND)
    list(APPEND DEMOSEG_ROS_MISSING "pkg-config modules roscpp, tf2_ros, sensor_msgs, nav_msgs, visualization_msgs, tf2_msgs")
  endif()
else()
  list(APPEND DEMOSEG_ROS_MISSING "pkg-config")
endif()
find_library(DEMOSEG_ROSBAG_STORAGE_LIB rosbag_storage)
find_path(DEMOSEG_PLUGINLIB_INCLUDE pluginlib/class_loader.hpp PATH_SUFFIXES pluginlib)
find_path(DEMOSEG_CLASS_LOADER_INCLUDE class_loader/class_loader.hpp PATH_SUFFIXES class_loader)
find_path(DEMOSEG_RCUTILS_INCLUDE rcutils/types.h PATH_SUFFIXES rcutils)
find_path(DEMOSEG_RCPPUTILS_INCLUDE rcpputils/filesystem_helper.hpp PATH_SUFFIXES rcpputils)
find_path(DEMOSEG_AMENT_INDEX_INCLUDE ament_index_cpp/get_package_prefix.hpp PATH_SUFFIXES ament_index_cpp)
find_path(DEMOSEG_PCL_CONVERSIONS_INCLUDE pcl_conversions/pcl_conversions.h)
foreach(v DEMOSEG_ROSBAG_STORAGE_LIB DEMOSEG_PLUGINLIB_INCLUDE DEMOSEG_CLASS_LOADER_INCLUDE DEMOSEG_RCUTILS_INCLUDE
          DEMOSEG_RCPPUTILS_INCLUDE DEMOSEG_AMENT_INDEX_INCLUDE DEMOSEG_PCL_CONVERSIONS_INCLUDE)
  if(NOT ${v})
    list(APPEND DEMOSEG_ROS_MISSING "${v}")
  endif()
endforeach()
# demoseg::youbot generates brics_actuator's messages with Debian's gencpp. Its script needs the system
# python (genmsg is a Debian python3 module; a python3 earlier on PATH, e.g. pyenv's, lacks it).
find_program(DEMOSEG_GENMSG_PYTHON python3 PATHS /usr/bin NO_DEFAULT_PATH)
find_file(DEMOSEG_GENCPP gen_cpp.py PATHS /usr/lib/gencpp NO_DEFAULT_PATH)
find_path(DEMOSEG_GENCPP_TEMPLATES msg.h.template PATHS /usr/share/gencpp NO_DEFAULT_PATH)
# The loopback-master tests start this (python3-rosmaster); without it they skip.
find_program(DEMOSEG_ROSMASTER rosmaster)

if(NOT DEMOSEG_ROS_MISSING)
  set(DEMOSEG_ROS_FOUND TRUE)
  if(NOT TARGET demoseg_ros_deps)
    add_library(demoseg_ros_deps INTERFACE)
    target_include_directories(demoseg_ros_deps SYSTEM INTERFACE ${DEMOSEG_ROS_PC_INCLUDE_DIRS}
      ${DEMOSEG_PLUGINLIB_INCLUDE} ${DEMOSEG_CLASS_LOADER_INCLUDE} ${DEMOSEG_RCUTILS_INCLUDE}
      ${DEMOSEG_RCPPUTILS_INCLUDE} ${DEMOSEG_AMENT_INDEX_INCLUDE} ${DEMOSEG_PCL_CONVERSIONS_INCLUDE})
    target_compile_options(demoseg_ros_deps INTERFACE ${DEMOSEG_ROS_PC_CFLAGS_OTHER})
    target_link_libraries(demoseg_ros_deps INTERFACE ${DEMOSEG_ROSBAG_STORAGE_LIB} ${DEMOSEG_ROS_PC_LINK_LIBRARIES}
                          console_bridge boost_filesystem)
  endif()
endif()
