# The end-to-end transfer flow (`tiangou run transfer`).
source: mpc            # mpc: simulate Go1 under convex MPC; or a path to a Go1 log (parquet/csv/lcm/json)
train_gaits: [Trot]    # retargeted clips of these gaits train the policy
variant: car           # retargeting variant of the training clips
ablation: true         # the 6 gaits x 7 variants ablation of retarget.ablation
optimise: false        # Bayesian optimisation of PPO (bo section) before the final training
register_policy: true         # export (TorchScript + ONNX) and register the policy as train.register_name@alias
