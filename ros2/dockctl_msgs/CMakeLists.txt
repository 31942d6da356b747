cmake_minimum_required(VERSION 3.8)
project(dockctl_msgs)

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)

rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/VehicleState.msg"
  "msg/Forces.msg"
  "msg/Thrusters.msg"
  "msg/Predock.msg"
  "msg/Observer.msg"
  "msg/Estimates.msg"
  "msg/Docking.msg"
  "msg/Navigation.msg"
  "msg/UsblFix.msg"
  "msg/DvlSample.msg"
  "msg/DepthSample.msg"
  "msg/AhrsSample.msg"
  "msg/CameraFrame.msg"
  "msg/Mission.msg"
)

ament_export_dependencies(rosidl_default_runtime)
ament_package()
