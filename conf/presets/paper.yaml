# Paper preset: the budgets of the paper (for bigger machines).
run: {seed: 0}
train: {num_envs: 256, num_steps_per_env: 24, total_env_steps: 60000000, workers: 16, save_interval: 500, eval_episodes: 32}
retarget: {ablation: {seconds: 8.0}}
gaits: {seconds: 8.0, physics: {log_hz: 100}}
