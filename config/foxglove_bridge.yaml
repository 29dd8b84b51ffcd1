# Parameters of the foxglove_bridge node (rgbd_human_ssm): the graph's scene on a local WebSocket for the
# Foxglove app (README, "Live 3D view without RViz"). Needs `pip install foxglove-sdk`. Use with:
#   rgbd-ssm run --foxglove [--foxglove-port 8765]       (pip install; this file is read by default)
#   ros2 run rgbd_human_ssm foxglove_bridge --ros-args --params-file config/foxglove_bridge.yaml
foxglove_bridge:
  ros__parameters:
    # Address the WebSocket server binds to: 127.0.0.1 = this machine only (the default, and the safe one);
    # 0.0.0.0 = every interface: anyone who reaches the machine can watch the cell (no authentication).
    host: "127.0.0.1"
    # WebSocket port; the app connects to ws://localhost:<port>. 0: any free port (logged at start).
    # Range [0, 65535].
    port: 8765
    # Frame of the scene (the graph's world_frame).
    world_frame: "world"
    # Most messages forwarded a second, Hz, per channel (0: that channel is off): the camera image, the body
    # mesh (mesh_recovery makes 9-15 a second here), each of human/points, scene/unknown_points and
    # human/joints, the robot (its poses come at 100 Hz), the SSM state and the closest-point line (the monitor
    # publishes at 100 Hz or more).
    # The messages in between are never deserialized by the bridge (a closed callback group, keep last 1).
    # Ranges [0, 60] except robot_rate and status_rate [0, 200].
    image_rate: 10.0
    mesh_rate: 10.0
    points_rate: 5.0
    robot_rate: 20.0
    status_rate: 20.0
    # Mesh colour: support (measured blue, hidden or unmeasured grey, seen through magenta: human/mesh's
    # support field) or flat (mesh_color).
    mesh_color_mode: "support"
    # RGBA in [0, 1] of the flat mesh and of the robot's collision shapes.
    mesh_color: [0.2, 0.6, 0.9, 0.8]
    robot_color: [0.9, 0.5, 0.1, 0.6]
    # A mesh, point cloud, robot or closest-point line not renewed for this long is removed from the view, s
    # (a stale picture must not look live). Range [0.1, 60.0].
    stale_after: 1.0
    # Nice value the bridge's process adds to its own (0: none): on saturated cores the viewer yields to the
    # safety nodes; its queues keep only the newest message, so a slow bridge shows fewer frames, never older
    # ones. Range [0, 19].
    niceness: 10
    # Subscribe to a topic only while a Foxglove client subscribes to its channel (checked every 0.5 s): with
    # no viewer the bridge takes nothing from the graph. false: every topic from the start.
    subscribe_on_demand: true
