# Parameters of the separation_monitor node (rgbd_human_ssm): ISO/TS 15066 speed and separation monitoring.
# Every term of S_p = S_h + S_r + S_s + C + Z_d + Z_r is documented in the README (units and sources).
separation_monitor:
  ros__parameters:
    # Least evaluation and publishing rate, Hz: a timer evaluates whenever nothing else did within a period.
    # Range [10.0, 2000.0].
    rate: 100.0
    # Highest evaluation rate on robot states, Hz: the rate rgbd-ssm evaluate's safety figures are measured at
    # (the generated scenarios' joint states are 100 Hz). A robot state within 0.9/max_rate of the last
    # evaluation is evaluated with the next one or by the timer (within 1.5/max_rate); new human data (a mesh,
    # a measured layer) is evaluated at once. 0: every robot state. At least rate. Range [0.0, 10000.0].
    max_rate: 100.0
    # Robot reaction time (perception + controller), s. Range [0.0, 5.0].
    T_r: 0.1
    # Robot stopping time from full speed (datasheet), s. Range [0.0, 10.0].
    T_s: 0.3
    # Robot deceleration limit, m/s^2. Range [0.001, 100.0].
    a_max: 3.0
    # Robot top speed toward the person at scale 1, m/s. Range [0.001, 10.0].
    v_max: 1.0
    # Intrusion distance (ISO 13855), m. Range [0.0, 2.0].
    C: 0.1
    # Perception uncertainty, m: the measured mesh joint error p95 is 0.28 m (README, walk past the robot);
    # lowering it below the error you measured on your cell trades safety for speed. Range [0.0, 2.0].
    Z_d: 0.3
    # Perception uncertainty of the mesh's triangles that the depth measured at all three corners (human/mesh's
    # support field: within the support tolerance plus the depth noise along the ray), m; hidden triangles keep
    # Z_d and triangles the camera saw through are left out. Range [0.0, 2.0].
    Z_d_seen: 0.1
    # Perception uncertainty of the measured person points (human/points: depth noise and the grid's spacing),
    # m. Range [0.0, 2.0].
    Z_d_points: 0.05
    # Perception uncertainty of unknown occupancy (scene/unknown_points), m; such points count as a person at
    # v_h_unknown. Range [0.0, 2.0].
    Z_d_unknown: 0.05
    # Occupied space behind each measured point along its ray (the hidden body), m. Range [0.0, 2.0].
    body_thickness: 0.1
    # Robot position uncertainty, m. Range [0.0, 1.0].
    Z_r: 0.02
    # Largest human acceleration, for a predicted mesh's uncertainty, m/s^2. Range [0.0, 50.0].
    a_h: 2.0
    # Least human speed toward the robot used, m/s. Range [0.0, 5.0].
    v_h_floor: 0.3
    # Human speed used when not measured (ISO 13855), m/s. Range [0.1, 5.0].
    v_h_unknown: 1.6
    # Separation at or below which it is a contact, m. Range [0.0, 1.0].
    contact_distance: 0.0
    # WARNING within this of S_p at full speed, m. Range [0.0, 5.0].
    warning_margin: 0.3
    # A zone is left only this far past its edge, m. Range [0.0, 0.99].
    hysteresis: 0.05
    # Largest rise of the speed scale, 1/s. Range [0.001, 1000000.0].
    ramp_up: 0.5
    # auto (after restart_clear_time clear) or manual (ssm/restart).
    restart_mode: "auto"
    # Clear time before an automatic restart, s. Range [0.0, 600.0].
    restart_clear_time: 1.0
    # Largest age of human data while the camera is expected, s. Range [0.01, 10.0].
    human_timeout: 0.5
    # Largest age of the robot state, s. Range [0.005, 10.0].
    robot_timeout: 0.1
    # A measured person point farther than this from the fitted mesh is not the mesh's (a reaching hand the fit
    # missed): it moves at its layer's own measured approach (v_h_unknown before there is one), not with the
    # mesh's velocity, m. Range [0.0, 2.0].
    points_explained: 0.25
    # Between new human data, a layer's last exact distance is reused, lowered by a bound on how far the robot
    # and the predicted person can have moved since (|t - t0| + ||R - R0|| r per shape), while that bound is at
    # most this, m: the published distance is never above the exact one and at most twice this below it.
    # 0: every evaluation exact. Range [0.0, 0.2].
    distance_reuse_tolerance: 0.05
    # QoS deadline offered on the ssm/* outputs, s: a controller may request it or longer and gets a
    # deadline-missed event when no message came within it (the monitor is gone). At least 2 / rate; 0: none
    # offered. Range [0.0, 10.0].
    output_deadline: 0.05
    # Human data must keep arriving (else: stop after human_timeout).
    camera_expected: true
    # Extra clearance per robot link, 'link=m'.
    link_padding: []
    # Extra clearance per body part, 'part=m'.
    body_part_padding: ["hand_left=0.05", "hand_right=0.05"]
    # Frame of the inputs and outputs.
    world_frame: "world"
    # The controller bridges' status (ssm_bridge's ssm/bridge_status): a bridge in fault (a robot that did not
    # slow down, a failed slider call) is a protective stop, named in ssm/status (bridge_fault), until it
    # reports none or stops publishing. "" ignores the bridges.
    bridge_status_topic: "ssm/bridge_status"
