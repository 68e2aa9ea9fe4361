# Deployment over LCM (section `deploy`, paper §IV-C): the push, the robot-side agent, the joint map.
lcm_url: "udpm://239.255.76.67:7667?ttl=0"   # ttl=0: multicast that never leaves this host
alias: champion                 # what `tiangou deploy` pushes by default: the best evaluated policy (`tiangou evaluate` moves it)
registry_name: tiangou-policy
deployed_alias: deployed        # moved to the version an agent accepted
chunk_size: 32768               # bytes per chunk
chunks_per_ms: 2.0
ack_timeout_s: 5.0
retries: 3
include_onnx: true
runtime: torchscript            # what the agent runs: torchscript or onnx
agent:
  robot: tiangou
  control_hz: 50.0
  watchdog_s: 0.09              # + one 2 ms wake: damping within 100 ms of the state stopping
  wake_s: 0.002
  damping_kd: 2.0
  ramp_s: 2.0
  max_target_rate: null         # rad/s; null: the robot's (safety in conf/robots/<robot>.yaml)
  torque_limit: null            # N·m: kp * |q_des - q| within this; null: the robot's
  kp: null                      # null: the policy's training gains (300 / 10)
  kd: null
  payload_kg: 0.0
  command_source: clip          # the observation's command: the selected clip's reference velocity, or the stick's
  yaw_weight: 0.5
  root_leash_m: 0.3             # the reference root runs ahead of the robot at most this far (0: re-anchor every tick)
  yaw_leash_rad: 0.5
  reverse_via_stand_s: 0.5      # forward <-> backward plays Stand this long first [s]; 0: every switch direct
  state_dir: null
  key_env: TIANGOU_DEPLOY_KEY
  key_file: null
  joystick: {max_forward: 0.9, max_backward: 0.8, max_yaw_rate: 1.0, deadband: 0.05, stop_switch: left_upper_switch, timeout_s: 0.5}
wire:                           # wire[i] = sign[i] * platform[order[i]]; identity for the lcm_position bridge
  order: [0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11]
  sign: [1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1]
