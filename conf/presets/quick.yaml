# Quick preset: tiny sizes so the end-to-end flow finishes in minutes on 2 cores.
ppo: {actor_hidden_dims: [256, 256], critic_hidden_dims: [256, 256], learning_rate: 3.0e-4, num_learning_epochs: 4, batch_size: 128}
train: {num_envs: 16, num_steps_per_env: 24, total_env_steps: 150000, save_interval: 100, eval_episodes: 8}
retarget: {ablation: {seconds: 1.5}}
gaits: {seconds: 1.5, start_stand_s: 0.5, physics: {log_hz: 50}}
bo: {trials: 4, train: {total_env_steps: 3000, num_envs: 8, eval_episodes: 2, eval_max_steps: 100}, gp: {min_fit_obs: 3, refit_every: 2}}
env: {episode_seconds: 4.0}
