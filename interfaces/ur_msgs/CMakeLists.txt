# A subset of ros-industrial/ur_msgs (Jazzy), for machines without ROS 2 packages (ROS 2 from PyPI wheels).
# Built by tools/build_interfaces.sh only when the real ur_msgs cannot be imported; COLCON_IGNORE keeps colcon
# from building it on a full ROS install, where the real package is used and nothing is shadowed.
cmake_minimum_required(VERSION 3.8)
project(ur_msgs)

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)

rosidl_generate_interfaces(${PROJECT_NAME} "srv/SetSpeedSliderFraction.srv")

ament_export_dependencies(rosidl_default_runtime)
ament_package()
