# The end-to-end transfer flow (`tiangou run transfer`).
source: mpc            # mpc: simulate Go1 under convex MPC; or a path to a Go1 log (parquet/csv/lcm/json)
train_gaits: [Trot]    # retargeted clips of these gaits train the policy
variant: car-jl        # CAR without the joint low-pass: on the MPC data JL (eta=0.12 at 100 Hz) lags the IK
                       # by ~80 ms and sinks feet below the ground in 5 of 6 gaits; CAR-JL passes every check
ablation: true         # the 6 gaits x 7 variants ablation of retarget.ablation
ppo_from: baseline     # the final training's PPO configuration: baseline (the ppo section) | bo (run or resume the
                       # bo section's study on the training clips, train its h*) | study:<name-or-path> (h* of a
                       # finished study under <state>/bo/, no trials run)
bo_gaits: null         # the gaits whose clips the bo stage's trials train on, a subset of train_gaits (null: all);
                       # beyond the paper (docs/training.md)
ppo_keep: []           # ppo fields the final training keeps from the ppo section over h* (beyond the paper),
                       # e.g. [gamma] with ppo.gamma=0.99; recorded as the ppo.kept tag
optimise: false        # the older switch for ppo_from: bo
register_policy: true         # export (TorchScript + ONNX) and register the policy as train.register_name@alias
evaluate_policy: true  # the registered policy through the robot agent on the paper's tests (section evaluate); 'champion' moves to it when better
pick:                  # the pick stage (beyond the paper): the final training's checkpoints walked through the agent
  enabled: false       # false: the last checkpoint is registered, as the paper's pipeline does
  every: 100           # every 100th iteration's checkpoint (a multiple of train.save_interval), and the last
  start: 0             # first iteration walked
  rule: all_sims       # champion (survival, tracking error) | tracked (segments first) | all_sims (worst simulator) | load | switches
  switches: 0          # switch times per pair of evaluate.switches also walked at each checkpoint (rule switches needs > 0)
  cross_check: [mujoco]  # simulators the sequence is walked in besides evaluate.backend
deploy: false          # push the registered policy to the robot agent at deploy.lcm_url (one must be running)
retarget_video:        # per training gait, Go1 (source) beside Tiangou (retargeted), feet contacts drawn: the cell's videos/
  enabled: true
  fps: 15.0
  width: 320           # one panel [px]; the video is two panels wide
  height: 180
  camera: iso
  distance_m: 2.6
  pitch_deg: -20.0
  fov_deg: 45.0
  renderer: pybullet   # pybullet or mujoco (auto: pybullet, where the retargeting's kinematics run)
  gif: false
