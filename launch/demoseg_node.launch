<!-- demoseg_node on a robot (docs/ros.md). Every parameter the node reads is listed with the library's
     default for the odom-refined variant; the node writes the values it uses back to its private namespace,
     so `rosparam get /demoseg_node` shows the rest. roslaunch finds nodes through packages: demoseg is a plain
     CMake project: a folder named demoseg with package.xml (beside this file) and demoseg_node, its parent on
     ROS_PACKAGE_PATH (docs/ros.md; tests/ros/check_launch.sh does this). Or run the node directly with the
     same parameters as _name:=value arguments. -->
<launch>
  <arg name="variant" default="odom-refined"/>               <!-- odom-refined, odom-naive, odom-naive-nofeedback, sac-ia -->
  <arg name="cloud" default="camera/depth_registered/points"/> <!-- organized sensor_msgs/PointCloud2 -->
  <arg name="camera_info" default="camera/depth_registered/camera_info"/>
  <arg name="odometry" default="tf"/>                         <!-- tf: odom -> the cloud's frame; topic: nav_msgs/Odometry -->
  <arg name="odom_frame" default="odom"/>
  <arg name="odom_topic" default="odom"/>
  <!-- The Kinect's mounting on the youBot (base_footprint -> the depth optical frame): measure it on your robot.
       x y z yaw pitch roll in metres and radians; -1.5708 0 -1.5708 turns a forward-looking camera into the
       optical convention (z forward, x right, y down). -->
  <arg name="camera_mount" default="0.25 0 0.45 -1.5708 0 -1.5708"/>
  <arg name="camera_frame" default="camera_depth_optical_frame"/>
  <arg name="publish_mount" default="true"/>

  <node if="$(arg publish_mount)" pkg="tf2_ros" type="static_transform_publisher" name="demoseg_camera_mount"
        args="$(arg camera_mount) base_footprint $(arg camera_frame)"/>

  <node pkg="demoseg" type="demoseg_node" name="demoseg_node" output="screen" required="false">
    <param name="variant" value="$(arg variant)"/>
    <param name="seed" value="42"/>
    <param name="cloud_topic" value="$(arg cloud)"/>
    <param name="camera_info_topic" value="$(arg camera_info)"/>
    <param name="odometry" value="$(arg odometry)"/>
    <param name="odom_frame" value="$(arg odom_frame)"/>
    <param name="odom_topic" value="$(arg odom_topic)"/>
    <param name="tf_timeout_s" value="0.1"/>
    <param name="odom_max_dt_s" value="0.05"/>
    <param name="threads" value="1"/>
    <!-- Intrinsics from CameraInfo by default; uncomment to give them here instead (then CameraInfo is ignored).
    <param name="camera/width" value="640"/> <param name="camera/height" value="480"/>
    <param name="camera/fx" value="580.0"/> <param name="camera/fy" value="580.0"/>
    <param name="camera/cx" value="319.5"/> <param name="camera/cy" value="239.5"/> -->
    <!-- Laser designation on the cloud's rgb (docs/hri.md); the tone plays where the robot has a speaker. -->
    <param name="designation/enabled" value="true"/>
    <param name="designation/ack_sound" value="true"/>
    <param name="designation/dwell/time_s" value="2.5"/>
    <param name="designation/gesture/tube_radius_m" value="0.015"/>
    <!-- Any PropagatorParams field, e.g.: -->
    <param name="min_overlap_fraction" value="0.25"/>
    <param name="scan/max_range_m" value="4.0"/>
    <param name="classify/k_sigma" value="3.5"/>
    <param name="registration/icp_max_iterations" value="30"/>
  </node>
</launch>
