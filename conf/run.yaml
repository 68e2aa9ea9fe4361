seed: 0
experiment_prefix: tiangou
log_artifacts: true
