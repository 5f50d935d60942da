<?xml version="1.0"?>
<package format="3">
  <name>tf2_msgs</name>
  <version>0.41.0</version>
  <description>
    The one message of tf2_msgs that hri-ros2's tests read (TFMessage, on /tf and /tf_static), built from the
    ROS 2 wheels by scripts/ros2-venv. A ROS 2 installation has the real package.
  </description>
  <maintainer email="hri-framework@users.noreply.github.com">HRI framework developers</maintainer>
  <license>BSD-3-Clause</license>
  <buildtool_depend>ament_cmake</buildtool_depend>
  <buildtool_depend>rosidl_default_generators</buildtool_depend>
  <depend>geometry_msgs</depend>
  <exec_depend>rosidl_default_runtime</exec_depend>
  <member_of_group>rosidl_interface_packages</member_of_group>
  <export><build_type>ament_cmake</build_type></export>
</package>
