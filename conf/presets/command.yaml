# Command preset: a command-following Tiangou policy on this kind of machine (2 cores), evaluated on the paper's tests.
# `tiangou run transfer --preset command` simulates Go1 through Stand, Trot, Backward Trot, Turn Left and Turn Right
# at the paper's joystick commands (0.9 m/s, -0.8 m/s, ±1.0 rad/s), retargets each with CAR-JL, trains one policy on
# all five looping clips (the clip's velocity is the command in the observation), registers it, and evaluates it
# through the robot agent (champion chosen by measurement). Budget and the figures it reached: README, "Evaluation".
transfer: {train_gaits: [Stand, Trot, Backward Trot, Turn Left, Turn Right], ablation: false}
gaits:
  seconds: 5.0
  physics: {log_hz: 100}
  gaits:
    Trot: {vx: 0.9}
    Backward Trot: {vx: -0.8}
    Turn Left: {yaw_rate: 1.0}
    Turn Right: {yaw_rate: -1.0}
retarget: {ablation: {seconds: 5.0}}
env:
  episode_seconds: 10.0
  loop: {mode: wrap, trim_start_s: 1.0}      # drop each gait's start-up second, then loop its cycle
  safety_clamp: {enabled: true}              # train under the robot agent's target limits
train: {num_envs: 32, workers: 2, total_env_steps: 4000000, save_interval: 100, eval_episodes: 8}
