# Quick preset: tiny sizes so the end-to-end flow finishes in minutes on 2 cores.
ppo: {actor_hidden_dims: [256, 256], critic_hidden_dims: [256, 256], learning_rate: 3.0e-4, num_learning_epochs: 4, batch_size: 128}
train: {num_envs: 16, num_steps_per_env: 24, total_env_steps: 150000, save_interval: 100, eval_episodes: 8}
retarget: {ablation: {seconds: 1.5}, dynamics: {closed_loop: {starts: 2, seconds: 1.0}}}
gaits: {seconds: 1.5, start_stand_s: 0.5, physics: {log_hz: 50}}
bo: {trials: 4, train: {total_env_steps: 3000, num_envs: 8, eval_episodes: 2, eval_max_steps: 100}, gp: {min_fit_obs: 3, refit_every: 2}}
env: {episode_seconds: 4.0}
evaluate:
  sequence:
    - {name: forward, seconds: 1.5, vx: 0.9}
    - {name: backward, seconds: 1.5, vx: -0.8}
    - {name: turn, seconds: 1.5, yaw_rate: 1.0}
    - {name: stand, seconds: 1.0}
  start_s: 2.5
  settle_s: 0.5
  mobility: {seconds: 2.0, load_at_s: 1.0, turn_seconds: 2.0}
  robustness: {seconds: 2.0, push_at_s: 1.0, push_newtons: [200.0], friction: [0.5, 1.25], mass_scale: [0.9, 1.1]}
  switches: {pairs: [[forward, backward]], count: 2, first_s: 1.5, after_s: 2.0, settle_s: 1.0}   # two switch walks
  video: {fps: 10.0, walks: [sequence]}   # one video (Tiangou beside Go1) at 10 fps: ~5 s on 2 cores
transfer: {retarget_video: {fps: 10.0}}   # the retarget stage's source-beside-retargeted video at 10 fps
