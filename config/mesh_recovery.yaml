# Parameters of the mesh_recovery node (rgbd_human_ssm). Its accuracy does not meet the
# project's targets (see the README); do not use it for safety yet.
mesh_recovery:
  ros__parameters:
    # mesh (the Anny body model fitted to the pose network and depth) or skeleton (depth-lifted keypoints).
    mode: "mesh"
    # frame_id of the outputs.
    world_frame: "world"
    # Latched geometry_msgs/PoseStamped of the camera in world (camera_ingest publishes it); "" = parameters.
    camera_pose_topic: "camera/pose"
    # Camera optical frame pose in world when camera_pose_topic is "": position (m), quaternion x, y, z, w.
    camera_position: [0.0, 0.0, 0.0]
    camera_orientation: [0.0, 0.0, 0.0, 1.0]
    # Largest colour/depth stamp difference paired, s.
    pairing_tolerance: 0.02
    # Depth window at each keypoint (px, odd) and the depth range used (m).
    depth_window: 5
    depth_min: 0.3
    depth_max: 8.0
    # Landmarks less visible than this (network score 0..1) get no depth.
    min_visibility: 0.5
    # People detected per frame: BlazePose GHUM full's detector and landmark models (shipped in mediapipe) run
    # directly, each person tracked (Hungarian assignment on 3D position and image overlap) with its own filters,
    # id and velocity; every person goes out in one human/mesh with a `person` field. 1 = mediapipe's
    # single-person solution (anyone else is unknown occupancy). Range [1, 10].
    max_people: 4
    # With a learned background (background_path) and max_people >= 2: foreground that no person's mask explains
    # and that reaches 0.5 m above the floor is looked at again by the landmark model (a person the detector
    # missed or merged with a neighbour: up to two regions a frame, ~15 ms each). false: the detector alone.
    search_foreground: true
    # With max_people >= 2: a tracked person no detection matches is looked for where their track predicts them,
    # by the landmark model in a tight upright box (a person the detector lost behind a neighbour: up to two
    # tracks a frame, ~15 ms each); kept only when the measured position is that track's. false: not looked for.
    search_tracks: true
    # Predict a person through missing frames up to this long, then drop the track (a track that ends inside the
    # image withholds human/mesh until the person is re-identified: the monitor stops), s.
    max_gap: 0.5
    # The person's velocity is published once its standard deviation is at most this, m/s; until then (a new
    # or coasting track) the monitor uses the unknown speed, 1.6 m/s. The filter reaches 0.25 m/s after 4
    # frames at 15 FPS; its velocity follows a step to 63 % in 0.20 s, 90 % in 0.27 s. Range [0.01, 5.0].
    velocity_trust_std: 0.3
    # A new detection (no track yet) whose visible keypoints have at least this many cells with depth, all
    # on the static background or the robot (the network saw a person in the robot or the empty cell), and
    # fewer foreground cells around them (a person hidden behind the robot shows some), is nobody; with fewer,
    # or one foreground keypoint cell, it stands (needs the depth scene; 0: never). Range [0, 33].
    refute_min_keypoints: 6
    # The body's girth (Anny's build and muscle) follows the measured torso surface over frames, starting from
    # the configured body with each new track (needs the depth scene). Off: seen head on, a heavy person's mesh
    # overestimate p95 fell from 7.5 to 6.3 cm and an average person's body stayed; walking past, it changed
    # body back and forth (the fit matches the front surface at the keypoints, so the front sees about a third
    # of a girth difference).
    shape_estimation: false
    # background.npz of the empty cell (`rgbd-ssm background EMPTY_CELL_BAG`, beside its calibration.yaml); ""
    # = none: the robot still explains its own pixels, but scene/unknown_points (a second person, an object, a
    # missed detection) is not published.
    background_path: ""
    # Grid step of the depth scene, px (must be the background's). Range [1, 16].
    scene_decimation: 4
    # Largest stamp difference between an image and the robot state (robot/collision_poses) that explains its
    # pixels, s; with none that close the robot's pixels are foreground (conservative). Range [0.0, 1.0].
    robot_state_tolerance: 0.25
    # The robot's top speed anywhere on its surface, m/s: the robot pixels' tolerance grows by this times the
    # stamp difference between the image and the robot state used. Range [0.0, 20.0].
    robot_max_speed: 2.0
    # A seen wrist reaches its measured depth point by two-bone IK (hands 9.6 -> 4.5 cm median on the walk past
    # the robot, +3.8 ms a frame; false = the arm chain only).
    snap_hands: true
    # Limbs refined against the measured surface: each segment turned about its proximal joint by projective
    # ICP on its z-buffer-visible vertices (core/depth_fit.py). Off: on the generated scenarios it lowered
    # MPJPE (walk past 6.6 -> 6.1 cm median) and the feet (9.8 -> 7.1 cm), but gave one raw-scale unsafe
    # evaluation on the reach from above (0 without) and costs about 20 ms a frame.
    depth_fit: false
    # The network of the next frame runs on its own thread while this one is fitted (mediapipe releases the
    # GIL). Off here: on this 2-core machine, shared with the other nodes, it raised the meshes a second by a
    # tenth (10.3 -> 11.4) but the latency camera -> /ssm/status by half (156 -> 228 ms median), the two
    # stages slowing each other; turn it on where mesh_recovery has two cores of its own.
    pipeline: false
    # Added to the process's nice value at start (Linux; 0 = leave it): where the cores are shared, the robot-state
    # path (robot_twin -> separation_monitor) gets the CPU before the body fit. 10 measured on this machine (500 Hz
    # joint states): joint state -> /ssm p99 115 -> 37 ms, meshes 10.8 -> 8.5 a second; but with other busy
    # processes on the cores the fit starves (a restarted node gave no mesh for 90 s). Range [0, 19].
    niceness: 0
    # The floor check (/diagnostics "mesh_recovery: floor"): the floor measured in the background's depth and
    # under the people's still feet, against the camera pose. A camera height off by more than
    # floor_height_tolerance (m) or a floor tilted by more than floor_tilt_tolerance (deg) is a WARN naming the
    # error (a wrong calibration shifts every distance). On generated bags the background's floor gave the camera
    # height within 0.2 cm and the tilt within 0.06 deg; 10 cm and 5 deg errors were all flagged, the correct
    # calibration never (benchmarks/floor_check.py). floor_height: the floor's z in world, m.
    floor_height: 0.0
    floor_height_tolerance: 0.05
    floor_tilt_tolerance: 2.0
    # Highest rate of human/markers, Hz (0 = never; only while subscribed).
    marker_rate: 5.0
    # Period of /diagnostics, s.
    diagnostics_period: 1.0
