seed: null            # set: the seed of every stage that has one (train.seed, bo.seed)
experiment_prefix: tiangou
log_artifacts: true
