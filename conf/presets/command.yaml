# Command preset: a command-following Tiangou policy on this kind of machine (2 cores), evaluated on the paper's tests.
# `tiangou run transfer --preset command` simulates Go1 through Stand, Trot, Backward Trot, Turn Left and Turn Right
# at the paper's joystick commands (0.9 m/s, -0.8 m/s, ±1.0 rad/s), retargets each with CAR-JL, tunes PPO on them by
# Bayesian optimisation (section bo below), trains one policy with the study's best configuration on all five
# looping clips (the clip's velocity is the command in the observation), registers it, and evaluates it
# through the robot agent (champion chosen by measurement). Budget and the figures it reached: README, "Evaluation".
transfer:
  train_gaits: [Stand, Trot, Backward Trot, Turn Left, Turn Right]
  ablation: false
  ppo_from: bo         # the paper's pipeline: BO on the command clips first, then the final training with its h*
  pick: {enabled: true, every: 40, start: 200}   # walk every 40th checkpoint from 200 through the agent (PyBullet
                       # and MuJoCo) and register the one whose worst simulator tracks best (beyond the paper)
bo:                    # the study of the bo stage: resumed by rerunning the command (same configuration, same file)
  study: command-min   # docs/bo-study-command-min.json is this study as it ran here (docs/bo.md)
  space: search_space_command.yaml   # Tables I and II with gamma held at 0.99: a 2 s horizon (beyond the paper)
  clip_reduce: min     # a trial scores by its worst clip, not the average that Stand rules (beyond the paper)
  trials: 20           # 6 Latin trials, then 14 by Thompson sampling in the trust region
  workers: 2           # two trials at once (a Dask LocalCluster of 2 single-threaded processes)
  env: {backend: mujoco}   # trials train and evaluate on MuJoCo (~2x PyBullet's training per CPU second); the final training on env.backend
  train: {total_env_steps: 100000, num_envs: 32, workers: 1, save_interval: 1000, eval_episodes: 5, eval_max_steps: 250}   # per trial: the paper's 1e5 env steps
  # The study on the forward Trot alone, h* among the trials (transfer.bo_gaits, bo.hstar; docs/bo-study-command-trot.json)
  # tells its configurations apart (values 34-94, not 6-23) but its policy walked no better through the agent
  # (tracking error 0.401, not 0.349; docs/training.md, "The forward Trot's study"). Its settings, as --set:
  #   "transfer.bo_gaits=[Trot]" bo.study=command-trot bo.hstar=trials bo.trials=16 bo.env.start.stand=0.0
  #   bo.train.total_env_steps=200000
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
    enabled: true                            # friction 0.5-1.25, trunk mass x0.9-1.1, 0-10 ms latency, pushes,
    payload_kg: [0.0, 40.0]                  # and a payload, capped where 4 legs carry it (docs/feasibility.md)
    payload_cap: feasible
    push: {enabled: true, interval_s: [3.0, 6.0], max_velocity: 0.3}
ppo: {gamma: 0.99}     # the final training's horizon, as the study's space holds it
train: {num_envs: 64, workers: 2, total_env_steps: 1500000, save_interval: 20, eval_episodes: 10}
