<?xml version="1.0"?>
<package format="3">
  <name>nav2_msgs</name>
  <version>1.4.2</version>
  <description>
    The one action of nav2_msgs that hri-ros2 speaks (NavigateToPose), built from the ROS 2 wheels by
    scripts/ros2-venv so that the tests' rclpy nodes can serve and call it. A Nav2 robot has the real package.
  </description>
  <maintainer email="hri-framework@users.noreply.github.com">HRI framework developers</maintainer>
  <license>Apache-2.0</license>
  <buildtool_depend>ament_cmake</buildtool_depend>
  <buildtool_depend>rosidl_default_generators</buildtool_depend>
  <depend>builtin_interfaces</depend>
  <depend>geometry_msgs</depend>
  <depend>action_msgs</depend>
  <exec_depend>rosidl_default_runtime</exec_depend>
  <member_of_group>rosidl_interface_packages</member_of_group>
  <export><build_type>ament_cmake</build_type></export>
</package>
