# Parameters of the handshake graph in ros__parameters form: the launch files pass this
# file to every node (ros2 run ... --ros-args --params-file), and the in-process
# runtime (`handshake replay`, `handshake demo`) loads the same file. Each node declares
# its parameters with descriptions and ranges (`ros2 param describe <node> <name>`);
# values not set here take the declared defaults.
/**:
  ros__parameters:
    robot: pepper                 # a profile in config/robots, or a path to one
    model_dir: ''                 # '' = the shipped models
    alpha_s: 0.67                 # target blending switch (paper: 20 frames at 30 fps)
    tau_s: 0.0333
    partner_lost_s: 0.5
    onset_distance_m: 0.03        # hand_predictor and promp_conditioner must agree
    held_out_start: true          # a still hand held out starts the reach without an onset
    interaction_timeout_s: 6.0    # s after the onset
    warn_period_s: 2.0

skeleton_ingest:
  ros__parameters:
    input_topic: /skeleton/bodies
    input_type: pose_array        # pose_array (Kinect v2 / 15 joints) or marker_array (K4ABT)
    base_frame: ''                # '' = the robot profile's base_frame
    # Camera pose in the robot base frame (p_base = R(rpy) p_camera + xyz). Calibrate
    # it for your camera; `handshake replay` computes it from each NTU recording.
    camera_xyz: [0.0, 0.0, 0.0]
    camera_rpy: [1.5707963, 0.0, 1.5707963]   # level Kinect v2 looking along +x
    max_partner_distance: 2.5
    max_joint_speed: 5.0

promp_conditioner:
  ros__parameters:
    method: promp_lstm            # promp_lstm | promp_tracked | straight_line
    expected_duration_s: 1.0667   # 32 frames at 30 fps
    horizon: 5
    velocity_timing: true         # slow robots advance the phase to arrive on time
    reachable_bounds: true        # slow robots aim for final postures they can reach in time

fake_robot:
  ros__parameters:
    physics_rate_hz: 240.0
    actuator: ideal               # ideal | profile (the profile's command delay and lag)

skeleton_replay:
  ros__parameters:
    topic: /skeleton/bodies
    rate: 1.0
    loop: false
