# CAR retargeting (paper §III-B/C, Algorithm 1). Constants as the paper states them.
source: go1
target: tiangou
frame_stride: 1           # use every k-th source frame (1: the source's own rate)
components:               # the five CAR components of variant "car"; car-<c> turns one off, ik all
  warm_start: true        # WS: IK starts from / rests at the previous frame's solution
  contact_consistency: true  # CC, Eq. 7: stance feet keep last frame's XY target
  hybrid_z: true          # HZ, Eq. 8: stance Z held from touchdown (hz.mode), swing Z absolute
  root_smoothing: true    # RS, Eq. 9: alpha (position EMA), beta (orientation slerp)
  joint_lowpass: true     # JL, Eq. 10: eta (joint EMA) + soft clipping to limits
contact_eps: 0.03         # [m] stance when source foot z < eps
alpha: 0.18
beta: 0.2
eta: 0.12
soft_clip_margin: 0.05    # [rad]
leg_scale: 1.0            # Eq. 3 source leg vector scale (1: Go1 step geometry kept, see foot_targets.py)
ik:
  backend: exact          # exact (platform: per-foot null-space + polish) | genloco (the paper's baseline: one IK2 call)
  seed: rest              # start from the rest pose (default, or q_t-1 under WS) | previous (last frame's solution)
  zero_abduction: false   # abduction joints set to 0 after the IK (GenLoco)
  genloco_damping: [0.1, 0.05, 0.01]   # genloco: per-leg jointDamping (abduction, hip, knee)
  max_iterations: 200
  residual_threshold: 1.0e-6
  joint_damping: 0.1
  refine: true
checks:
  max_penetration: 0.01   # [m]
  max_stance_gap: 0.03    # [m] median stance-foot gap to the ground (feet that never come down fail)
  max_stance_slip_speed: null   # [m/s] mean sliding speed of stance feet; null: not checked (CAR as printed
                          # slides 0.5 m/s: its joint low-pass lags the feet), measured either way (beyond the paper)
  joint_tolerance: 1.0e-6 # [rad]
  root_height_range: [0.6, 1.3]   # x standing height
ablation:
  gaits: [Pace, Trot, Bound, Canter, Turn Left, Turn Right]
  variants: [ik, car, car-ws, car-cc, car-hz, car-rs, car-jl]
  seconds: 4.0
  source: mpc
  readings: [platform]    # readings of the paper's open equations: platform, paper_reading, paper_printed (presets)
  rates: []               # [Hz] resample the source first, e.g. [100, 60, 30]; []: its own rate
# How the paper's open equations are read (docs/retarget_readings.md; the presets paper_reading / paper_printed)
rs: {weight: new}                   # Eq. 9: alpha, beta weight the new raw pose (as printed) | previous
jl: {weight: new}                   # Eq. 10: eta weights the new IK solution (as printed) | previous
cc: {reference: previous_target}    # Eq. 7: lock to last frame's target | previous_fk (Algorithm 1's prev_toe_fk)
hz: {mode: touchdown_height}        # Eq. 8: hold the touchdown height | hip_increment (+ change of z_src - z_src,hip)
metrics: {slip_contact: source_height}  # paper's Eq. 6 contact set: source_height (z < eps) | target_height | source_flags
root_anchor: root_point   # the target point on the source root: root_point (Eq. 2, ½(centre+head)) | centre (turns pivot about the body)
# Dynamic checks (tiangou/retarget/dynamics.py, docs/feasibility.md): quasi-static torques by a stance QP, and the
# zero-action hold in the env; listed by name beside the kinematic checks
dynamics:
  enabled: true
  stance: target_height   # which feet carry: target_height (foot sphere within contact_eps) | source_flags
  contact_eps: 0.03       # [m]
  mu: 0.8                 # friction pyramid of the stance QP
  accel_window_s: 0.05    # [s] centre-of-mass acceleration averaged over
  transmission: null      # gear ratio per joint kind for these figures (null: the robot YAML's)
  max_torque_ratio_p95: 1.0
  gate: warn              # a failed dynamic check in the transfer flow: warn | fail
  closed_loop: {enabled: true, starts: 8, seconds: 3.0, min_ratio: 0.5, max_drift: 0.15, min_survival_s: 1.0}
# Feasibility-aware retargeting (beyond the paper; all off: CAR as printed; the preset `feasible` turns them on)
feasibility:
  pivot: {enabled: false, min_yaw_rate: 0.3, window_s: 1.0}   # turns pivot about the body centre
  timing: {enabled: false, duty: 0.7}       # stretch each foot's stance to this share of its cycle
  posture: {enabled: false, raise_m: auto, max_ratio: 0.85, max_raise_m: 0.10, inset_m: 0.0}   # raise the body [m] | auto; feet inset towards the midline [m]
  speed: {mode: none, factor: 1.0, max_speed: 0.9, max_froude: 0.15}   # none | scale | cap | froude
