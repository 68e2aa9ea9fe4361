# Tiangou, the heavy wheel-legged robot of the paper, built parametrically.
# Paper figures carried exactly: 80 kg in all (the trunk takes what the rest leaves), 4 legs of
# 3 revolute joints with the paper's peak torque (torque_limits), 2 undriven hub-motor wheels and 2 casters on single
# trailing (sprung) arms that extend the body length by more than 0.4 m in legged mode,
# body/leg ratio 1.10 / (0.30 + 0.30) = 1.83, standing height 0.50 m, PD Kp=300, Kd=10.
name: tiangou
description: Tiangou heavy wheel-legged robot (target robot), legged mode
base_link: base
build:
  total_mass: 80.0
  trunk: {size: [1.2, 0.5, 0.25]}
  hip_offset: [0.55, 0.25, 0.0]
  thigh_offset_y: 0.08
  hip: {length: 0.08, radius: 0.06, mass: 2.5}
  thigh: {length: 0.30, radius: 0.04, mass: 2.2}
  calf: {length: 0.30, radius: 0.025, mass: 0.9}
  foot: {radius: 0.03, mass: 0.3}
  wheels:
    - {kind: hub, position: [-0.75, 0.22, -0.05], radius: 0.15, width: 0.08, mass: 5.0}
    - kind: caster
      position: [0.62, 0.20, -0.08]
      radius: 0.10
      width: 0.06
      mass: 1.5
      suspension: {length: 0.15, mass: 0.8, stiffness: 400.0, damping: 8.0, travel: 0.3}
  joint_damping: 0.05
  joint_friction: 0.0
legs:
  FR: {joints: [FR_extension_joint, FR_thigh_joint, FR_calf_joint], foot: FR_foot, hip_link: FR_hip}
  FL: {joints: [FL_extension_joint, FL_thigh_joint, FL_calf_joint], foot: FL_foot, hip_link: FL_hip}
  RR: {joints: [RR_extension_joint, RR_thigh_joint, RR_calf_joint], foot: RR_foot, hip_link: RR_hip}
  RL: {joints: [RL_extension_joint, RL_thigh_joint, RL_calf_joint], foot: RL_foot, hip_link: RL_hip}
default_pose: [0.0, 0.67079, -1.34157]  # feet under the thigh joints, base 0.50 m up
joint_limits:
  lower: [-0.8, -1.5, -2.6]
  upper: [0.8, 3.0, -0.5]
torque_limits: [57.5, 57.5, 57.5]  # the servo's peak torque [N·m]: the PD clamp in the env and the simulated robot
pd: {kp: 300.0, kd: 10.0}   # the env's and the agent's gains unless env.kp / env.kd are set
safety:                     # the command limits (tiangou.robots.safety): env.safety_clamp, the robot agent, the bundle
  torque_limit: null        # kp |q_des - q| within this [N·m]; null: the peak joint torque above
  max_target_rate: 30.0     # [rad/s]: 0.6 rad per 50 Hz tick (a trot's reference alone moves ~10 rad/s)
foot_radius: 0.03
markers:
  centre: [0.0, 0.0, 0.0]
  head: [0.55, 0.0, 0.0]
  tail: [-0.55, 0.0, 0.0]
reference_figures:
  paper_mass_kg: 80.0
  paper_body_leg_ratio: 1.83
  paper_peak_torque_nm: 57.5
  paper_standing_height_m: 0.50
  paper_wheel_length_extension_m: 0.4
