# Feasible preset: the command preset's clips made within Tiangou's actuators (docs/feasibility.md).
# On top of `command` (Go1 under MPC at the paper's joystick commands, CAR-JL at 100 Hz): turns about the body
# centre, the body raised until 2-leg stance is within the knees, stances stretched, and the gravity offset
# from the true centre of mass. This file repeats the command preset's clip sections, so `--preset feasible` alone
# makes the same clips; `--preset command+feasible` puts these sections over the whole command preset (its
# training options, randomisation, pick and evaluation), with this file's train section over the command one's.
transfer: {train_gaits: [Stand, Trot, Backward Trot, Turn Left, Turn Right], ablation: false}
gaits:
  seconds: 5.0
  physics: {log_hz: 100}
  gaits:
    Trot: {vx: 0.9}
    Backward Trot: {vx: -0.8}
    Turn Left: {yaw_rate: 1.0}
    Turn Right: {yaw_rate: -1.0}
retarget:
  ablation: {seconds: 5.0}
  root_anchor: centre
  feasibility:
    timing: {enabled: true, duty: 0.7}
    pivot: {enabled: true}
    posture: {enabled: true, raise_m: auto, max_ratio: 0.7, max_raise_m: 0.10, inset_m: 0.08}
    speed: {mode: none}
env:
  episode_seconds: 10.0
  loop: {mode: wrap, trim_start_s: 1.0}
  safety_clamp: {enabled: true}
  gravity_offset_share: com
train: {num_envs: 32, workers: 2, total_env_steps: 4000000, save_interval: 100, eval_episodes: 8}
