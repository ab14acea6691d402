<?xml version="1.0"?>
<!-- roslaunch finds nodes through packages. demoseg is a plain CMake project: make a folder named demoseg
     holding this file and demoseg_node (a copy or a symlink), put its parent on ROS_PACKAGE_PATH, and
     `roslaunch demoseg_node.launch` finds pkg="demoseg" type="demoseg_node" (docs/ros.md). -->
<package format="2">
  <name>demoseg</name>
  <version>0.1.0</version>
  <description>demoseg_node: the segmentation-plane propagator of the demoseg library as a ROS 1 node</description>
  <maintainer email="demoseg@users.noreply.github.com">demoseg developers</maintainer>
  <license>BSD-3-Clause</license>
</package>
