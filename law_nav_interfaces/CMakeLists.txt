cmake_minimum_required(VERSION 3.8)
project(law_nav_interfaces)

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
include(cmake/drop_missing_include_dirs.cmake)

rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/CellPose.msg"
  "msg/Hall.msg"
  "msg/Line.msg"
  "msg/View.msg"
  "msg/Observation.msg"
  "msg/Outcome.msg"
  "action/FollowInstruction.action"
)
drop_missing_include_dirs()

ament_export_dependencies(rosidl_default_runtime)
ament_package()
