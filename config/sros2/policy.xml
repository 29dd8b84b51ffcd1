<?xml version="1.0" encoding="UTF-8"?>
<!-- Copyright 2026 The rgbd_human_ssm authors
     SPDX-License-Identifier: Apache-2.0

     SROS2 access-control policy of the rgbd_human_ssm graph (sros2 policy format 0.2.0). One enclave per
     node; each node may publish, subscribe and serve exactly what it uses (its own topics, plus what every
     rclpy node needs: publishing /rosout and /parameter_events, /clock for use_sim_time, and its parameter and type
     description services). Everything else is denied (the DDS permissions' default).

     Names are as the nodes use them in namespace "/" (relative names resolve under the profile's ns). With a
     namespace (ssm.launch.py namespace:=cell1), set ns="/cell1" in every profile; with remappings
     (e.g. joint_states:=/ur/joint_states), write the remapped names here. The "controller" enclave is a
     template for the robot controller that consumes /ssm/*: rename its node to your controller's.
     README.md, section "Security", has the commands (ros2 security create_keystore / create_enclave /
     create_permission) and how to start the nodes with their enclaves. -->
<policy version="0.2.0">
  <enclaves>
    <enclave path="/rgbd_human_ssm/camera_ingest">
      <profiles>
        <profile ns="/" node="camera_ingest">
          <topics publish="ALLOW">
            <topic>camera/color/image_raw</topic>
            <topic>camera/color/camera_info</topic>
            <topic>camera/aligned_depth_to_color/image_raw</topic>
            <topic>camera/pose</topic>
            <topic>/diagnostics</topic>
            <topic>/rosout</topic>
            <topic>/parameter_events</topic>
          </topics>
          <topics subscribe="ALLOW">
            <topic>input/color/image_raw</topic>
            <topic>input/color/camera_info</topic>
            <topic>input/depth/image_raw</topic>
            <topic>input/depth/camera_info</topic>
            <topic>/clock</topic>
          </topics>
          <services reply="ALLOW">
            <service>~/describe_parameters</service>
            <service>~/get_parameter_types</service>
            <service>~/get_parameters</service>
            <service>~/get_type_description</service>
            <service>~/list_parameters</service>
            <service>~/set_parameters</service>
            <service>~/set_parameters_atomically</service>
          </services>
        </profile>
      </profiles>
    </enclave>
    <enclave path="/rgbd_human_ssm/robot_twin">
      <profiles>
        <profile ns="/" node="robot_twin">
          <topics publish="ALLOW">
            <topic>robot_description</topic>
            <topic>robot/collision_poses</topic>
            <topic>robot/markers</topic>
            <topic>/diagnostics</topic>
            <topic>/rosout</topic>
            <topic>/parameter_events</topic>
          </topics>
          <topics subscribe="ALLOW">
            <topic>joint_states</topic>
            <topic>/clock</topic>
          </topics>
          <services reply="ALLOW">
            <service>~/describe_parameters</service>
            <service>~/get_parameter_types</service>
            <service>~/get_parameters</service>
            <service>~/get_type_description</service>
            <service>~/list_parameters</service>
            <service>~/set_parameters</service>
            <service>~/set_parameters_atomically</service>
          </services>
        </profile>
      </profiles>
    </enclave>
    <enclave path="/rgbd_human_ssm/mesh_recovery">
      <profiles>
        <profile ns="/" node="mesh_recovery">
          <topics publish="ALLOW">
            <topic>human/mesh</topic>
            <topic>human/faces</topic>
            <topic>human/joints</topic>
            <topic>human/velocities</topic>
            <topic>human/markers</topic>
            <topic>human/points</topic>
            <topic>scene/unknown_points</topic>
            <topic>/diagnostics</topic>
            <topic>/rosout</topic>
            <topic>/parameter_events</topic>
          </topics>
          <topics subscribe="ALLOW">
            <topic>camera/color/image_raw</topic>
            <topic>camera/aligned_depth_to_color/image_raw</topic>
            <topic>camera/color/camera_info</topic>
            <topic>camera/pose</topic>
            <topic>robot_description</topic>
            <topic>robot/collision_poses</topic>
            <topic>/clock</topic>
          </topics>
          <services reply="ALLOW">
            <service>~/describe_parameters</service>
            <service>~/get_parameter_types</service>
            <service>~/get_parameters</service>
            <service>~/get_type_description</service>
            <service>~/list_parameters</service>
            <service>~/set_parameters</service>
            <service>~/set_parameters_atomically</service>
          </services>
        </profile>
      </profiles>
    </enclave>
    <enclave path="/rgbd_human_ssm/separation_monitor">
      <profiles>
        <profile ns="/" node="separation_monitor">
          <topics publish="ALLOW">
            <topic>ssm/speed_scale</topic>
            <topic>ssm/protective_stop</topic>
            <topic>ssm/min_distance</topic>
            <topic>ssm/status</topic>
            <topic>ssm/closest_points</topic>
            <topic>/diagnostics</topic>
            <topic>/rosout</topic>
            <topic>/parameter_events</topic>
          </topics>
          <topics subscribe="ALLOW">
            <topic>robot_description</topic>
            <topic>robot/collision_poses</topic>
            <topic>human/mesh</topic>
            <topic>human/faces</topic>
            <topic>human/velocities</topic>
            <topic>human/points</topic>
            <topic>scene/unknown_points</topic>
            <topic>ssm/bridge_status</topic>
            <topic>/clock</topic>
          </topics>
          <services reply="ALLOW">
            <service>ssm/restart</service>
            <service>~/describe_parameters</service>
            <service>~/get_parameter_types</service>
            <service>~/get_parameters</service>
            <service>~/get_type_description</service>
            <service>~/list_parameters</service>
            <service>~/set_parameters</service>
            <service>~/set_parameters_atomically</service>
          </services>
        </profile>
      </profiles>
    </enclave>
    <!-- ssm_bridge with every adapter (jtc, ur_slider, percent) and the UR driver's reported scaling: drop the
         rules of the adapters a cell does not use -->
    <enclave path="/rgbd_human_ssm/ssm_bridge">
      <profiles>
        <profile ns="/" node="ssm_bridge">
          <topics publish="ALLOW">
            <topic>/joint_trajectory_controller/speed_scaling_input</topic>
            <topic>/speed_ovr</topic>
            <topic>ssm/bridge_status</topic>
            <topic>/diagnostics</topic>
            <topic>/rosout</topic>
            <topic>/parameter_events</topic>
          </topics>
          <topics subscribe="ALLOW">
            <topic>ssm/speed_scale</topic>
            <topic>ssm/protective_stop</topic>
            <topic>joint_states</topic>
            <topic>robot_description</topic>
            <topic>/speed_scaling_state_broadcaster/speed_scaling</topic>
            <topic>/clock</topic>
          </topics>
          <services reply="ALLOW">
            <service>~/describe_parameters</service>
            <service>~/get_parameter_types</service>
            <service>~/get_parameters</service>
            <service>~/get_type_description</service>
            <service>~/list_parameters</service>
            <service>~/set_parameters</service>
            <service>~/set_parameters_atomically</service>
          </services>
          <services request="ALLOW">
            <service>/io_and_status_controller/set_speed_slider</service>
          </services>
        </profile>
      </profiles>
    </enclave>
    <enclave path="/rgbd_human_ssm/controller">
      <profiles>
        <profile ns="/" node="controller">
          <topics publish="ALLOW">
            <topic>/rosout</topic>
            <topic>/parameter_events</topic>
          </topics>
          <topics subscribe="ALLOW">
            <topic>ssm/speed_scale</topic>
            <topic>ssm/protective_stop</topic>
            <topic>ssm/min_distance</topic>
            <topic>ssm/status</topic>
            <topic>/clock</topic>
          </topics>
          <services reply="ALLOW">
            <service>~/describe_parameters</service>
            <service>~/get_parameter_types</service>
            <service>~/get_parameters</service>
            <service>~/get_type_description</service>
            <service>~/list_parameters</service>
            <service>~/set_parameters</service>
            <service>~/set_parameters_atomically</service>
          </services>
          <services request="ALLOW">
            <service>ssm/restart</service>
          </services>
        </profile>
      </profiles>
    </enclave>
  </enclaves>
</policy>
