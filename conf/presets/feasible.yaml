# Feasible preset: the command preset's clips made within Tiangou's actuators (docs/feasibility.md).
# On top of `command`'s clip sections (Go1 under MPC at the paper's joystick commands, CAR-JL at 100 Hz), the
# options of `feasible_clips`: turns about the body centre, the body raised until 2-leg stance is within the knees,
# stances stretched, and the gravity offset from the true centre of mass. This file repeats the command preset's
# clip sections, so `--preset feasible` alone makes the same clips, and trains with the library's training options.
# For the command preset's training options (reward, switches, starts, randomisation, pick) on these clips, put
# the options over it: `--preset command+feasible_clips`, or the measured recipe `command_walk_feasible`.
extends: feasible_clips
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
env:
  episode_seconds: 10.0
  loop: {mode: wrap, trim_start_s: 1.0}
  safety_clamp: {enabled: true}
train: {num_envs: 32, workers: 2, total_env_steps: 4000000, save_interval: 100, eval_episodes: 8}
