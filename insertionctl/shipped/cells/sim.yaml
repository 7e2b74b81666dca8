# The default cell: today's simulated UR5e in PyBullet. Every value is the code's default,
# written out; a cell file may leave any of them out.
name: sim
description: >
  Simulated UR5e with the parallel gripper and two wrist cameras, driven by the task-space
  impedance controller in PyBullet.
backend: sim

cameras:
  size_px: 64  # image width and height (the recipe's collect.image_size sets it for collection today)
  fov_deg: 45.0  # vertical field of view: the hole stays in view under the collection spread
  tilt_deg: 45.0  # each optical axis off the tool axis, cameras on opposite sides of the fingers
  distance_mm: 110.0  # camera to aim point
  aim_depth_mm: 40.0  # aim point below the TCP: just below the pin tips
  near_mm: 10.0  # near clipping plane
  far_mm: 1000.0  # far clipping plane
  supersample: 1  # render k x k points per pixel and average them (1: off)
  serials: []  # simulated cameras have none

controller:
  impedance:
    stiffness_n_per_mm: 2.0  # translational K
    damping_ns_per_mm: 0.12  # translational D
    rot_stiffness_nm_per_rad: 60.0  # rotational K
    rot_damping_nms: 1.0  # rotational D: much higher, the light wrist diverges at the physics rate
    max_position_error_mm: 10.0  # clip of the position error: pressing force at most K times this
    max_rotation_error_deg: 5.729577951308232  # clip of the rotation error (0.1 rad)
  motion:
    speed_mm_s: 50.0  # linear setpoint speed
    acceleration_mm_s2: 500.0  # linear setpoint acceleration
    angular_speed_deg_s: 28.64788975654116  # angular setpoint speed (0.5 rad/s)
    angular_acceleration_deg_s2: 286.4788975654116  # angular setpoint acceleration (5 rad/s^2)

workspace:  # robot base frame
  low_mm: [-800.0, -800.0, 0.0]  # lowest corner every TCP target must stay above
  high_mm: [800.0, 800.0, 800.0]  # highest corner every TCP target must stay below

force_limit_n: 40.0  # contact force above which a motion stops

sim:
  dt_s: 0.001  # physics step
  control_period: 8  # physics steps per setpoint update (125 Hz)
  ft_period: 2  # physics steps per force/torque sample (500 Hz)
  solver_iterations: 50  # constraint solver iterations per step
  max_joint_speed_deg_s: 343.77467707849394  # faster joints declare the simulation unstable (6 rad/s)
  max_penetration_mm: 2.0  # deeper contact declares the simulation unstable
  slip_threshold_mm: 0.2  # grasp drift after which a slipping plug stays where it went
