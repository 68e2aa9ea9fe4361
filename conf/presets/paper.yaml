# Paper preset: the budgets of the paper (for bigger machines).
train: {num_envs: 256, num_steps_per_env: 24, total_env_steps: 60000000, workers: 16, save_interval: 500, eval_episodes: 32}
retarget: {ablation: {seconds: 8.0}}
gaits: {seconds: 8.0, physics: {log_hz: 100}}
bo: {trials: 70, mode: hierarchical, hierarchical: {arch_trials: 10, ppo_trials: 20, pool_architectures: 4, pool_ppo: 7}, train: {total_env_steps: 100000}, retrain_best: true}
env: {sim_dt: 0.002, control_dt: 0.02, episode_seconds: 10.0}
