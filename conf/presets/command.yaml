# Command preset: a command-following Tiangou policy on this kind of machine (2 cores), evaluated on the paper's tests.
# `tiangou run transfer --preset command` simulates Go1 through Stand, Trot, Backward Trot, Turn Left and Turn Right
# at the paper's joystick commands (0.9 m/s, -0.8 m/s, ±1.0 rad/s), retargets each with CAR-JL, tunes PPO by
# Bayesian optimisation on the forward Trot clip (section bo below), trains one policy with the study's best
# configuration on all five looping clips (the clip's velocity is the command in the observation), walks its
# checkpoints through the robot agent, registers the best, and evaluates it (docs/training.md, "The paper's
# pipeline walks"). The committed study (docs/bo-study-command-trot.json) is reused, with no trial run, by
# `--set transfer.ppo_from=study:docs/bo-study-command-trot.json`.
transfer:
  train_gaits: [Stand, Trot, Backward Trot, Turn Left, Turn Right]
  ablation: false
  ppo_from: bo         # the paper's pipeline: BO first, then the final training with its h*
  bo_gaits: [Trot]     # the study's trials train on the forward Trot alone (beyond the paper): over five clips the
                       # trials' values barely differ (docs/bo.md, "Several clips"); the final training takes all five
  pick: {enabled: true, every: 20, start: 200}   # walk every 20th checkpoint from 200 through the agent (PyBullet
                       # and MuJoCo) and register the one whose worst simulator tracks best (beyond the paper):
                       # walking checkpoints are isolated (1 to 3 of 18 track every segment)
bo:                    # the study of the bo stage: resumed by rerunning the command (same configuration, same file)
  study: command-trot  # docs/bo-study-command-trot.json is this study as it ran here (docs/bo.md)
  space: search_space_command.yaml   # Tables I and II with gamma held at 0.99: a 2 s horizon (beyond the paper)
  clip_reduce: min     # a trial scores by its worst clip (one clip here: its average)
  hstar: trials        # h* among the configurations trials ran, by posterior mean (beyond the paper; docs/bo.md)
  trials: 16           # 6 Latin trials, then 10 by Thompson sampling in the trust region
  workers: 2           # two trials at once (a Dask LocalCluster of 2 single-threaded processes)
  # trials train and evaluate on MuJoCo (~2x PyBullet's training per CPU second), with no starts from Stand (no
  # Stand clip in the study) and with the 0-40 kg payload (capped at the feasible 11.1 kg) under which the
  # committed study ran; the final training keeps the env section below
  env: {backend: mujoco, start: {stand: 0.0}, randomization: {payload_kg: [0.0, 40.0]}}
  train: {total_env_steps: 200000, num_envs: 32, workers: 1, save_interval: 1000, eval_episodes: 5, eval_max_steps: 250}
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
  backend: mujoco                            # ~3x PyBullet on this machine; the evaluation walks in PyBullet
  episode_seconds: 10.0
  loop: {mode: wrap, trim_start_s: 1.0}      # drop each gait's start-up second, then loop its cycle
  safety_clamp: {enabled: true}              # train under the robot agent's target limits
  # what the joystick does to the policy (docs/training.md): beyond the paper, each explicit
  reward: {command: {weight: 0.5}}           # half the reward pays for the commanded speed and yaw rate
  termination: {max_heading_error: 0.8}      # a turn that does not turn ends
  switch: {enabled: true, interval_s: [2.0, 5.0]}   # clip and command switches within an episode
  start: {rest: 0.2, stand: 0.2, stand_s: [0.5, 2.0]}  # starts from rest and from Stand, as the agent hands over
  randomization:
    enabled: true                            # friction 0.5-1.25, trunk mass x0.9-1.1, 0-10 ms latency, pushes;
    payload_kg: [0.0, 0.0]                   # no payload: with 0-11.1 kg from the first step no checkpoint walked
    payload_cap: feasible                    # (docs/training.md); [0, 40] is capped where 4 legs carry it
    push: {enabled: true, interval_s: [3.0, 6.0], max_velocity: 0.3}
ppo: {gamma: 0.99}     # the final training's horizon, as the study's space holds it
# 128 envs over 2 workers (3,072-sample rollouts) and 1.6M env steps: the budget at which the one-training recipe
# walked (docs/training.md, "The committed recipe in one training")
train: {num_envs: 128, workers: 2, total_env_steps: 1600000, save_interval: 20, eval_episodes: 10}
