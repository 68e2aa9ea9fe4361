# CAR retargeting (paper §III-B/C, Algorithm 1). Constants as the paper states them.
source: go1
target: tiangou
frame_stride: 1           # use every k-th source frame (1: the source's own rate)
components:               # the five CAR components of variant "car"; car-<c> turns one off, ik all
  warm_start: true        # WS: IK starts from / rests at the previous frame's solution
  contact_consistency: true  # CC, Eq. 7: stance feet keep last frame's XY target
  hybrid_z: true          # HZ, Eq. 8: stance Z hip-relative from the initial height, swing Z absolute
  root_smoothing: true    # RS, Eq. 9: alpha (position EMA), beta (orientation slerp)
  joint_lowpass: true     # JL, Eq. 10: eta (joint EMA) + soft clipping to limits
contact_eps: 0.03         # [m] stance when source foot z < eps
alpha: 0.18
beta: 0.2
eta: 0.12
soft_clip_margin: 0.05    # [rad]
leg_scale: 1.0            # Eq. 3 source leg vector scale (1: Go1 step geometry kept, see foot_targets.py)
ik:
  max_iterations: 200
  residual_threshold: 1.0e-6
  joint_damping: 0.1
  refine: true
checks:
  max_penetration: 0.01   # [m]
  max_stance_gap: 0.03    # [m] median stance-foot gap to the ground (feet that never come down fail)
  joint_tolerance: 1.0e-6 # [rad]
  root_height_range: [0.6, 1.3]   # x standing height
ablation:
  gaits: [Pace, Trot, Bound, Canter, Turn Left, Turn Right]
  variants: [ik, car, car-ws, car-cc, car-hz, car-rs, car-jl]
  seconds: 4.0
  source: mpc
