# Parameters of the camera_ingest node (rgbd_human_ssm). Use with:
#   ros2 run rgbd_human_ssm camera_ingest --ros-args --params-file config/camera_ingest.yaml -p path:=<folder>
camera_ingest:
  ros__parameters:
    # Frame source: folder (color/, depth/, intrinsics.yaml), tum (TUM RGB-D layout), realsense (pyrealsense2),
    # or topics (pass-through of another driver's topics, see input_*).
    source: "folder"
    # Sequence folder for folder/tum.
    path: ""
    # Intrinsics YAML/JSON; "" = <path>/intrinsics.yaml (folder) or the published freiburg calibration (tum).
    intrinsics_file: ""
    # Publishing rate of file sources, Hz; 0 = the sequence's own timing (timestamps.txt, fps, TUM times).
    rate: 0.0
    # Restart a file sequence at its end.
    loop: false
    # Stamp file frames with the dataset's own times (true) or the node clock at publication (false).
    use_source_stamps: false
    # Largest colour/depth stamp difference that is paired, s.
    pairing_tolerance: 0.02
    # frame_id of the images (REP 103 optical frame).
    frame_id: "camera_color_optical_frame"
    # frame_id of camera/pose.
    world_frame: "world"
    # Camera optical frame pose in world_frame: position (m) and orientation quaternion x, y, z, w (unit norm).
    camera_position: [0.0, 0.0, 0.0]
    camera_orientation: [0.0, 0.0, 0.0, 1.0]
    # Output colour encoding: rgb8 or bgr8.
    color_encoding: "rgb8"
    # Output depth encoding: 16UC1 (mm, 0 = none) or 32FC1 (m, NaN = none).
    depth_encoding: "16UC1"
    # Depth outside [depth_min, depth_max] is marked invalid, m.
    depth_min: 0.1
    depth_max: 10.0
    # Temporal depth averaging over this many frames (1 = off; only samples within 5 cm of the newest).
    temporal_window: 1
    # Spatial depth filter over valid pixels: none, median or gaussian; kernel in px (odd).
    spatial_filter: "none"
    filter_kernel: 5
    # Input stamps further ahead of the node clock than this are dropped (source topics), s.
    max_future: 1.0
    # A pair stamped this much before the last published one is a clock reset (bag loop, restarted driver):
    # logged, and the stamp order starts over; smaller steps back are dropped as out of order. 0: never, s.
    # Range [0.0, 3600.0].
    stamp_reset_threshold: 1.0
    # A pair whose colour and depth equal the previous pair's byte for byte is a repeat; after this many repeats
    # in a row the next are dropped as frozen until the image changes (sources topics and realsense: a frozen
    # driver re-sending one frame with new stamps; a real sensor's depth noise never repeats). -1: off (a
    # noise-free simulator showing a static scene). Range [-1, 1000].
    repeated_frame_limit: 1
    # Inputs for source topics (absolute names of the other driver's topics).
    input_color_topic: "/input/color/image_raw"
    input_color_info_topic: "/input/color/camera_info"
    input_depth_topic: "/input/depth/image_raw"
    # Depth camera_info of an unregistered depth stream ("" = depth is registered to colour).
    input_depth_info_topic: ""
    # Depth optical frame pose in the colour optical frame (m; x, y, z, w), for registration.
    depth_to_color_position: [0.0, 0.0, 0.0]
    depth_to_color_orientation: [0.0, 0.0, 0.0, 1.0]
    # RealSense stream size (px) and rate (Hz), and the serial number to open ("" = the first device).
    realsense_width: 640
    realsense_height: 480
    realsense_fps: 30
    realsense_serial: ""
    # Period of /diagnostics, s.
    diagnostics_period: 1.0
