# Parameters of the robot_twin node (rgbd_human_ssm). Use with:
#   ros2 run rgbd_human_ssm robot_twin --ros-args --params-file config/robot_twin.yaml
robot_twin:
  ros__parameters:
    # URDF or .xacro file of the robot: a path, or package://<pkg>/<path> (shipped: urdf/ur5e.urdf,
    # urdf/indy_rp2.urdf). Exclusive with robot_description.
    urdf_path: "package://rgbd_human_ssm/urdf/ur5e.urdf"
    # URDF XML text of the robot instead of a file ("" = use urdf_path).
    robot_description: ""
    # xacro arguments, each "name:=value" (only for a .xacro urdf_path); none by default.
    # xacro_args: ["ur_type:=ur5e", "tf_prefix:=left_"]
    # Prepended to every link and joint name (like ur_description's tf_prefix).
    prefix: ""
    # Folders searched for collision meshes (package://pkg/path is tried as <folder>/pkg/path); none by default.
    # mesh_search_paths: ["/opt/meshes"]
    # frame_id of the published poses and markers; the robot root link is placed in it by base_*.
    world_frame: "world"
    # Robot root link pose in world_frame: position (m) and orientation quaternion x, y, z, w (unit norm).
    base_position: [0.0, 0.0, 0.0]
    base_orientation: [0.0, 0.0, 0.0, 1.0]
    # Joint positions up to this far outside their URDF limits are clamped, further ones rejected (rad or m).
    limit_tolerance: 0.02
    # Start positions of the actuated joints (URDF order, rad or m); left out: publish nothing until every
    # joint has been received on /joint_states.
    # initial_positions: [0.0, -1.5708, 1.5708, -1.5708, -1.5708, 0.0]
    # A stamp earlier than the last accepted one by more than this is a clock reset (bag loop), s; 0: never.
    stamp_reset_threshold: 1.0
    # Highest rate of /robot/markers, Hz (0: never; markers go out only while someone subscribes).
    marker_rate: 30.0
    # RGBA of the robot markers, each in [0, 1].
    marker_color: [0.9, 0.5, 0.1, 0.6]
    # Joint states older than this are reported stale in /diagnostics, s.
    joint_state_timeout: 0.5
    # Joint-state messages already queued when one is handled are merged into the same kinematics pass
    # (the newest stamp is published), at most this many; 0 poses every message on its own.
    max_coalesce: 100
    # Highest rate of /robot/collision_poses, Hz: a joint state within 0.9/max_rate of the last pose is merged
    # into the next one (sent within 1.5 periods); a 1 kHz controller then costs 100 poses a second here and
    # downstream, not 1,000. 0: a pose for every accepted message. Range [0.0, 10000.0].
    max_rate: 100.0
    # Period of /diagnostics, s.
    diagnostics_period: 1.0
