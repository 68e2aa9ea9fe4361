# Unitree Go1, written as primitives from Unitree's published constants (go1_description).
# Mass by these constants: trunk 5.204 + 4 x (hip 0.591 + thigh 0.92 + calf 0.1359 + foot 0.06)
# + 12 rotors x 0.089 = 13.10 kg. The paper quotes 10.4 kg (see README: the difference).
name: go1
description: Unitree Go1 quadruped (source robot), primitive geometry from Unitree's constants
base_link: trunk
build:
  trunk: {size: [0.3762, 0.0935, 0.114], mass: 5.204}
  hip_offset: [0.1881, 0.04675, 0.0]
  thigh_offset_y: 0.08
  hip: {length: 0.04, radius: 0.046, mass: 0.591}
  thigh: {length: 0.213, radius: 0.0245, mass: 0.92}
  calf: {length: 0.213, radius: 0.016, mass: 0.1359}
  foot: {radius: 0.02, mass: 0.06}
  rotor: {mass: 0.089, radius: 0.035, length: 0.02}
  joint_damping: 0.01
  joint_friction: 0.0
legs:
  FR: {joints: [FR_hip_joint, FR_thigh_joint, FR_calf_joint], foot: FR_foot, hip_link: FR_hip}
  FL: {joints: [FL_hip_joint, FL_thigh_joint, FL_calf_joint], foot: FL_foot, hip_link: FL_hip}
  RR: {joints: [RR_hip_joint, RR_thigh_joint, RR_calf_joint], foot: RR_foot, hip_link: RR_hip}
  RL: {joints: [RL_hip_joint, RL_thigh_joint, RL_calf_joint], foot: RL_foot, hip_link: RL_hip}
default_pose: [0.0, 0.9, -1.8]          # per leg: hip, thigh, calf [rad]
joint_limits:
  lower: [-0.863, -0.686, -2.818]
  upper: [0.863, 4.501, -0.888]
torque_limits: [23.7, 23.7, 35.55]      # [N·m]
pd: {kp: 100.0, kd: 2.0}
foot_radius: 0.02
# base_rotation: [0, 0, 0]  # URDF base orientation when standing x-forward z-up (motion_imitation INIT_ROT); rpy [rad] or quaternion xyzw
markers:                                # base frame [m]; head/tail at the front/rear hip line
  centre: [0.0, 0.0, 0.0]
  head: [0.1881, 0.0, 0.0]
  tail: [-0.1881, 0.0, 0.0]
reference_figures:
  paper_mass_kg: 10.4
  paper_body_leg_ratio: 0.97
