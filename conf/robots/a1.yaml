# Unitree A1 (a motion_imitation / GenLoco source robot), from the URDF that ships with pybullet_data.
# Numbers from that URDF: limits, efforts; default pose and gains as motion_imitation uses them.
name: a1
description: Unitree A1 quadruped (pybullet_data a1/a1.urdf)
urdf: pybullet_data:a1/a1.urdf   # package:path, found through the installed pybullet_data package
base_link: trunk
legs:
  FR: {joints: [FR_hip_joint, FR_upper_joint, FR_lower_joint], foot: FR_toe, hip_link: FR_hip}
  FL: {joints: [FL_hip_joint, FL_upper_joint, FL_lower_joint], foot: FL_toe, hip_link: FL_hip}
  RR: {joints: [RR_hip_joint, RR_upper_joint, RR_lower_joint], foot: RR_toe, hip_link: RR_hip}
  RL: {joints: [RL_hip_joint, RL_upper_joint, RL_lower_joint], foot: RL_toe, hip_link: RL_hip}
default_pose: [0.0, 0.9, -1.8]          # per leg: hip, upper, lower [rad]
joint_limits:
  lower: [-0.802851455917, -1.0471975512, -2.69653369433]
  upper: [0.802851455917, 4.18879020479, -0.916297857297]
torque_limits: [20.0, 55.0, 55.0]       # URDF efforts [N·m]
pd: {kp: 100.0, kd: 1.0}
foot_radius: 0.02                       # FR_toe collision sphere
markers:                                # base frame [m]; head/tail at the front/rear hip line
  centre: [0.0, 0.0, 0.0]
  head: [0.183, 0.0, 0.0]
  tail: [-0.183, 0.0, 0.0]
