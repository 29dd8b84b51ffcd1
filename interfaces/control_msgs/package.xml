<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>control_msgs</name>
  <version>5.8.0</version>
  <description>
    A subset of ros-controls/control_msgs (Jazzy: 5.8.0) with the one interface rgbd_human_ssm's ssm_bridge uses ("msg/SpeedScalingFactor.msg"), the same on the
    wire (the same definition, so the same RIHS01 type hash). Built by rgbd_human_ssm's set-up only where the
    real package is missing; never on a full ROS install (COLCON_IGNORE).
  </description>
  <maintainer email="rgbd_human_ssm@example.com">rgbd_human_ssm authors</maintainer>
  <license>Apache-2.0</license>

  <buildtool_depend>ament_cmake</buildtool_depend>
  <buildtool_depend>rosidl_default_generators</buildtool_depend>
  <exec_depend>rosidl_default_runtime</exec_depend>
  <member_of_group>rosidl_interface_packages</member_of_group>

  <export>
    <build_type>ament_cmake</build_type>
  </export>
</package>
