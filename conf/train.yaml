# PPO training budget, checkpoints and evaluation (section `train`).
num_envs: 64
num_steps_per_env: 24
total_env_steps: 2000000     # the paper trains 6e7 steps (preset `paper`)
seed: 0
device: cpu
workers: 1                   # subprocess workers of the vectorised env
save_interval: 50            # checkpoint every N iterations (uploaded to MLflow)
eval_episodes: 8             # M deterministic episodes: the average return y of Algorithm 2
eval_max_steps: null         # null: the env's time limit
clips: []                    # reference clip files; empty: the synthetic trot reference (development only)
register_name: tiangou-policy
register_alias: candidate
torch_threads: 1             # the simulator shares the process: torch's extra threads only compete with it
update_threads: null         # torch threads of the PPO update alone; null: torch_threads; workers: as many as train.workers (pays only on otherwise idle cores)
fused_adam: true             # Adam's fused kernel (~4x faster step on the CPU); false: the per-tensor loop's numerics bit for bit
split_update: auto           # the critic's half of the PPO update on a second thread (bitwise rsl-rl's weights); auto: where it applies and 2+ CPUs; false: rsl-rl's update
