# The imurig_msgs ROS 2 interface package: the .msg files next to this file, so that ROS 2
# tools (ros2 bag, ros2 topic echo, rclpy/rclcpp nodes) can use the types of imurig sessions.
# Build it in a colcon workspace (`colcon build --packages-select imurig_msgs`), e.g. with this
# directory linked as src/imurig_msgs.
cmake_minimum_required(VERSION 3.8)
project(imurig_msgs)

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(builtin_interfaces REQUIRED)
find_package(std_msgs REQUIRED)

# rosidl wants each file as <base>:msg/<Name>.msg (the directory names the interface kind).
# The package root is this msg/ directory itself, so the base is its parent.
get_filename_component(_imurig_base "${CMAKE_CURRENT_SOURCE_DIR}" DIRECTORY)
rosidl_generate_interfaces(${PROJECT_NAME}
  "${_imurig_base}:msg/InclinometerReading.msg"
  "${_imurig_base}:msg/PlanStep.msg"
  "${_imurig_base}:msg/SerialTraffic.msg"
  "${_imurig_base}:msg/SessionEvent.msg"
  DEPENDENCIES builtin_interfaces std_msgs
)

ament_export_dependencies(rosidl_default_runtime)
ament_package()
