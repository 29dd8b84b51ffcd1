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

  <!-- RViz: `ros2 launch rgbd_human_ssm ssm.launch.py rviz:=true` starts it with config/ssm.rviz -->
  <exec_depend>rviz2</exec_depend>

  <!-- Python runtime with a rosdep key (checked against rosdistro's rosdep/python.yaml; a new key must be
       checked there too, and added to test/test_package_layout.py's list). These resolve to the
       distribution's packages, older than the releases tested here (requirements.txt). -->
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-lxml</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-trimesh-pip</exec_depend>
  <!-- torch: the distribution's CPU build; tested with torch 2.13.0 from pip (`pip install torch==2.13.0`) -->
  <exec_depend>python3-torch</exec_depend>
  <exec_depend>python3-numba</exec_depend>
  <exec_depend>python3-rosbags-pip</exec_depend>
  <exec_depend>python3-opencv</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>python3-tqdm</exec_depend>
  <exec_depend>python3-psutil</exec_depend>
  <!-- Python runtime WITHOUT a rosdep key: from pip, as `pip install .` (setup.py install_requires) or
       requirements.txt pins them; the README's "On a full ROS 2 Jazzy install" gives the command.
         pytorch-kinematics, python-fcl, embreex, plotly, anny (the body model, Apache-2.0, with roma, warp-lang
         and safetensors), ai-edge-litert (runs BlazePose's models per person), and mediapipe's runtime dependencies absl-py, attrs, flatbuffers, protobuf>=4.25.3,<5
         (python3-protobuf exists, but the distributions' protobuf 3 is too old for mediapipe 0.10.14).
       mediapipe==0.10.14 itself: pip install it without its dependencies (pip's no-deps option;
         requirements-nodeps.txt says why).
         python3-mediapipe-pip exists, but it installs the newest mediapipe with its declared dependencies
         (jax, jaxlib, opencv-contrib-python, which would overwrite python3-opencv's cv2), so it is not used.
       Optional: smplx (SMPL bodies, `pip install '.[smpl]'`), foxglove-sdk (the Foxglove bridge,
         `pip install '.[foxglove]'`), pyrealsense2 (camera_ingest source:=realsense). -->

  <!-- Tests (pytest, as `make test` runs them; test/test_lint.py runs ruff) -->
  <test_depend>python3-pytest</test_depend>
  <test_depend>python3-hypothesis</test_depend>
  <test_depend>python3-pytest-timeout</test_depend>
  <test_depend>python3-ruff-pip</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
