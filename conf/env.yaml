# The Tiangou imitation environment (tiangou/sim, paper §III-A and §III-D).
robot: tiangou
backend: pybullet      # physics: pybullet (the reference, as the paper's and GenLoco's), mujoco (CPU, ~3x), mujoco_warp (GPU)
mujoco:                # the MuJoCo backends only (tiangou/sim/mujoco_worlds.py, docs/simulators.md)
  integrator: implicitfast   # the actuators' Kd integrated implicitly
  cone: pyramidal
  solref: [0.005, 1.0]       # contact time constant [s] (>= 2 sim_dt), damping ratio: stiffer than MuJoCo's 0.02, as PyBullet stands (docs/simulators.md)
  solimp: [0.9, 0.95, 0.001, 0.5, 2.0]  # impedance dmin, dmax, width [m], midpoint, power
  iterations: 50
  threads: 1                 # threads stepping one batch's worlds (MjData each, in C)
  warp_device: cuda          # mujoco_warp only
sim_dt: 0.002          # physics at 500 Hz
control_dt: 0.02       # policy at 50 Hz (10 physics steps per action)
kp: null               # PD, computed in Python at every physics step in torque mode; null: the robot's pd.kp
kd: null               # null: the robot's pd.kd
torque_limit: null     # PD torque clamp [N·m]; null: the robot's peak joint torques (conf/robots/<robot>.yaml)
action_mode: offset    # target = reference pose + action_scale * a (+ gravity offset); or "absolute"
action_scale: 0.25
action_clip: 4.0
gravity_offset: true   # target += τ_static / Kp so an 80 kg Tiangou does not sag 14 cm under PD
gravity_offset_share: equal  # equal (m g/4 per foot) | com (the lever rule of the true centre of mass: rear legs ~56 %)
ref_horizon: [1, 2]    # future reference frames in the observation [control steps]
episode_seconds: 10.0
rsi: true
loop:                  # wrap: cyclic clips repeat, root carried over (motion_imitation LoopMode Wrap); none: the clip's end truncates
  mode: wrap
  min_fraction: 0.5
  trim_start_s: 0.0     # drop each clip's first seconds (the start-up transient of a gait cut from a programme)
switch:                # clip (and command) switches within an episode, as the joystick makes them (beyond the paper)
  enabled: false
  interval_s: [2.0, 5.0]  # time between switches, drawn uniformly; the new clip starts at its phase-consistent frame
start:                 # besides RSI (which copies the reference's velocity)
  rest: 0.0            # share of episodes that start with zero joint and base velocity
  stand: 0.0           # share that start on the Stand clip and switch to the drawn clip after stand_s
  stand_s: [0.5, 2.0]
leash:                 # the robot agent's leash in training: the reference root pulled back to <= distance / yaw
  enabled: false
  distance: 0.3        # [m], as deploy.agent.leash
  yaw: 0.5             # [rad], as deploy.agent.yaw_leash
min_start_steps: 10
clip_sampling: duration
friction: 1.0
payload_kg: 0.0        # extra base mass for the load test (0-40 kg)
reward:                # Eq. 13 with GenLoco/motion-imitation kernels
  w_pose: 0.6
  w_velocity: 0.1
  w_root_pose: 0.15
  w_root_velocity: 0.15
  pose_scale: 5.0
  velocity_scale: 0.1
  root_pose_scale: 20.0
  root_rot_ratio: 0.5
  root_velocity_scale: 2.0
  root_ang_vel_ratio: 0.1
  normalize_size: true
  size_reference: 0.3762   # Go1 front-to-rear hip distance [m]
  command:                 # beyond the paper: r = (1 - weight) r_Eq13 + weight r_command (docs/training.md)
    weight: 0.0            # 0: Eq. 13 alone
    sigma_lin: 0.25        # exp(-|v_cmd - v|^2 / sigma_lin), planar velocity in the heading frame [(m/s)^2]
    sigma_yaw: 0.25        # exp(-(w_cmd - w)^2 / sigma_yaw), yaw rate [(rad/s)^2]
    yaw_share: 0.5
termination:
  max_root_distance: 0.6
  max_tilt: 0.8
  non_foot_contact: true
  max_heading_error: null  # [rad]; null: off
randomization:
  enabled: false
  friction: [0.5, 1.25]
  mass_scale: [0.9, 1.1]
  latency: [0.0, 0.01]
  payload_kg: [0.0, 0.0]   # added to payload_kg per episode
  payload_cap: none        # feasible: top capped at what 4 legs carry with payload_margin (docs/feasibility.md)
  payload_margin: 0.2
  payload_from_env_steps: 0   # a curriculum (beyond the paper): no payload in training until this many env steps,
  payload_ramp_env_steps: 0   # then the range's top grows from its low end over this many (0: all at once)
  push: {enabled: false, interval_s: [3.0, 6.0], max_velocity: 0.3}   # base velocity kicks [m/s per planar axis]
safety_clamp:          # the robot agent's target limits during training too (tiangou.sim.actions.safe_target_window)
  enabled: false
  torque_limit: null   # Kp * |target - q| within this [N m]; null: the robot's (safety in conf/robots/<robot>.yaml)
  max_target_rate: null  # [rad/s]; null: the robot's
