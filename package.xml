<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>rgbd_human_ssm</name>
  <version>0.1.0</version>
  <description>
    RGB-D human body mesh recovery in world coordinates, a robot digital twin from URDF and joint states,
    minimum human-robot distance and ISO/TS 15066 speed-and-separation monitoring (speed scale and
    protective stop), replayable from ROS 2 bags.
  </description>
  <maintainer email="maintainers@rgbd-human-ssm.invalid">rgbd_human_ssm maintainers</maintainer>
  <license>Apache-2.0</license>

  <buildtool_depend>ament_python</buildtool_depend>

  <!-- ROS runtime -->
  <exec_depend>rclpy</exec_depend>
  <exec_depend>ament_index_python</exec_depend>
  <exec_depend>builtin_interfaces</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>std_srvs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>visualization_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>shape_msgs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>xacro</exec_depend>
  <exec_depend>launch</exec_depend>
  <exec_depend>launch_ros</exec_depend>

  <!-- Python runtime (rosdep keys) -->
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-lxml</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-trimesh-pip</exec_depend>
  <exec_depend>python3-torch</exec_depend>
  <exec_depend>python3-pytorch-kinematics-pip</exec_depend>
  <exec_depend>python3-fcl-pip</exec_depend>
  <exec_depend>python3-numba</exec_depend>
  <exec_depend>python3-tqdm</exec_depend>
  <exec_depend>python3-psutil</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>python3-rosbags-pip</exec_depend>
  <exec_depend>python3-yourdfpy-pip</exec_depend>
  <exec_depend>python3-opencv</exec_depend>
  <!-- pip only: anny (body model, Apache-2.0) and mediapipe==0.10.14 (install it with no deps, see the README) -->
  <exec_depend>python3-mediapipe-pip</exec_depend>

  <!-- Tests -->
  <test_depend>python3-pytest</test_depend>
  <test_depend>python3-hypothesis</test_depend>
  <test_depend>python3-pytest-timeout</test_depend>
  <test_depend>ruff</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
