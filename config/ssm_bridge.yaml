# Parameters of the ssm_bridge node (rgbd_human_ssm): the monitor's scale and stop into robot controllers.
#   ros2 run rgbd_human_ssm ssm_bridge --ros-args --params-file config/ssm_bridge.yaml
# Not a safety-rated function: see the README's "Wiring the controllers" (the protective stop also goes to a
# safety-rated input of the robot).
ssm_bridge:
  ros__parameters:
    # Controllers to command, any of: jtc (control_msgs/SpeedScalingFactor to the stock
    # joint_trajectory_controller), ur_slider (the UR driver's set_speed_slider service), percent (Int16 0..100).
    adapters: ["jtc"]
    # jtc: the controller's speed scaling input (transient local, as the controller subscribes).
    jtc_topic: "/joint_trajectory_controller/speed_scaling_input"
    # ur_slider: the UR driver's service (ur_msgs/srv/SetSpeedSliderFraction).
    ur_slider_service: "/io_and_status_controller/set_speed_slider"
    # percent: the peers' override topic (std_msgs/Int16, 0..100, rounded down).
    percent_topic: "/speed_ovr"
    # The driver's applied scaling (std_msgs/Float64), checked against the command ("" = none), e.g.
    # "/speed_scaling_state_broadcaster/speed_scaling".
    reported_scaling_topic: ""
    # The reported scaling is in percent (0..100): the UR driver's speed_scaling_state_broadcaster publishes its
    # factor x 100 (ur_controllers/src/speed_scaling_state_broadcaster.cpp; its README says 0..1, its code
    # multiplies by 100). false: a fraction (0..1).
    reported_scaling_percent: true
    # Monitor outputs (ssm/speed_scale, ssm/protective_stop) older than this command 0, s.
    input_timeout: 0.25
    # Checks per second (staleness, slider, verification), Hz.
    rate: 50.0
    # ur_slider: least change sent (fraction); a decrease past it, and 0, go at once.
    slider_hysteresis: 0.05
    # ur_slider: least time between calls that raise the speed, s.
    slider_min_interval: 0.2
    # ur_slider: a call without a response after this is a fault, s.
    slider_timeout: 0.5
    # The verified slowdown: the robot's speed (from joint_states, as a fraction of robot_description's velocity
    # limits) must be within the command x nominal_speed + speed_tolerance by stopping_time + verify_margin
    # after each command, else the bridge commands 0 and says so.
    verify_slowdown: true
    # T_s, the robot's stopping time, s (the separation monitor's T_s).
    stopping_time: 0.3
    # Extra time the robot has to follow a command, s. The fault is raised by stopping_time + verify_margin +
    # one joint-state period (+ the DDS hop): within T_s + 0.1 s at joint states of 100 Hz or more.
    verify_margin: 0.05
    # The cell's programmed speed as a fraction of the velocity limits (1.0: any speed at scale 1).
    nominal_speed: 1.0
    # Speed allowed above the command, fraction of the velocity limits.
    speed_tolerance: 0.03
    # A fault (failed slider call, robot not slowing down) commands 0 for this long after its cause is gone, s.
    fault_hold: 1.0
    # ssm/bridge_status on every change of the command (change) or at every check (every).
    status_on: "change"
