# Evaluation of a registered policy in simulation (section `evaluate`, paper §IV-C, Figs. 9-17).
sequence:                # Figs. 12-15: "forward-backward-turn-stand" under the joystick
  - {name: forward, seconds: 5.0, vx: 0.9}
  - {name: backward, seconds: 5.0, vx: -0.8}
  - {name: turn, seconds: 5.0, yaw_rate: 1.0}
  - {name: stand, seconds: 3.0}
start_s: 3.0             # standing start: the agent's 2 s ramp, then the policy with a zero command
settle_s: 1.0            # speeds are averaged after each segment's first second
tolerance: 0.25          # tracked: within 25 % of the command
stand_tolerance: 0.15    # stand: mean speed under 0.15 m/s and yaw rate under 0.15 rad/s
transport: lockstep      # lockstep (memq://, repeatable) or lcm (the deploy section's lcm_url, real time)
backend: pybullet        # the simulator of every walk: pybullet (the reference) or mujoco
cross_check: [pybullet, mujoco]  # sim-to-sim: the sequence walked again in each of these other than backend ([]: none)
go1: true                # Go1 under the platform's MPC on the same sequence
joints: {tiangou: FR_extension_joint, go1: FR_hip_joint}   # the paper's "FR-Hip": the FR abduction joint
mobility:                # Fig. 16 (speeds without and with load), Fig. 17 (load put on mid-walk, a long turn)
  enabled: true
  seconds: 8.0
  payload_kg: 40.0
  load_at_s: 3.0
  turn_seconds: 8.0
  speed_window_s: 0.5
robustness:              # survival of a forward walk, one disturbance at a time
  enabled: true
  seconds: 6.0
  push_newtons: [100.0, 200.0, 400.0]
  push_at_s: 2.0
  push_duration_s: 0.2
  friction: [0.5, 0.75, 1.0, 1.25]
  mass_scale: [0.9, 1.1]
switches:                # command switches at count points of the gait cycle (beyond the paper; README "Command switches")
  enabled: true
  pairs: [[forward, backward], [backward, forward], [forward, left]]   # (first, second) joystick commands
  count: 6               # switch times per pair: the first command for first_s, first_s + step_s, ...
  first_s: 2.0
  step_s: 0.08
  after_s: 5.0           # then the second command this long
  settle_s: 2.0          # held: no fall, base >= min_height_m from the switch on, and after settle_s
  min_height_m: 0.35     #   min_fraction of the commanded speed (forward speed, or yaw rate for a turn) or more
  min_fraction: 0.5
video:                   # videos of the walks (WebM/VP9 + PNG poster): in MLflow (videos/) and in report.html
  enabled: true
  walks: [sequence, load_mid_walk, push, cross_check]   # push: the strongest of robustness.push_newtons
  fps: 15.0
  width: 320             # one panel [px]; the sequence is Tiangou and Go1 side by side (two panels)
  height: 180
  camera: iso            # side, front, back, iso (fixed views: the floor grid streams past) or chase
  distance_m: 2.6
  pitch_deg: -20.0
  fov_deg: 45.0
  renderer: auto         # auto: the simulator of the walk; or pybullet, mujoco
  gif: false
paper:
  forward_mps: 1.1
  backward_mps: -0.8
  turn_radps: [0.6, 0.7]
  go1_forward_mps: 0.8
  go1_turn_radps: 0.8
  no_load_peak_mps: 1.233
  load_peak_mps: 0.719
  height_m: [0.50, 0.39, 0.42]
  fr_hip_peak_torque_nm: [5.0, 2.0]
learning_runs: {}       # Figs. 9-10: label -> training run id (e.g. {baseline: RUN, BO: RUN}); {}: the candidate's own
compare_with: champion   # the candidate is compared with this alias on the same evaluation (null: none)
promote_alias: champion  # moved to the candidate when it is better (survival, then tracking error)
