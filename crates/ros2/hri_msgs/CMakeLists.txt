cmake_minimum_required(VERSION 3.8)
project(hri_msgs)

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(geometry_msgs REQUIRED)
find_package(sensor_msgs REQUIRED)
find_package(std_msgs REQUIRED)

rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/Belief.msg"
  "msg/Capture.msg"
  "msg/Detection.msg"
  "msg/Door.msg"
  "msg/Goal.msg"
  "msg/HumanAnswer.msg"
  "msg/HumanQuery.msg"
  "msg/MissionStatus.msg"
  "msg/MoveResult.msg"
  "msg/VPack.msg"
  DEPENDENCIES geometry_msgs sensor_msgs std_msgs
)

ament_export_dependencies(rosidl_default_runtime)
ament_package()
