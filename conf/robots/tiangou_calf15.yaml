# A reading of Tiangou beyond the paper: its knee (calf) joints geared 1.5:1, the rest as conf/robots/tiangou.yaml.
# The paper gives one figure, 57.5 N·m, and does not say whether a joint is geared. At 57.5 N·m direct drive no gait
# carries 40 kg (docs/feasibility.md). 1.5:1 is the smallest knee ratio under which (a) the feasible preset's forward
# trot with 40 kg is within the knee limit at p95 (1.46 of 57.5 N·m needed), and (b) the command preset's trot with
# 40 kg asks no more of the knee (p95 1.74 of its limit) than the unloaded trot asks of the direct-drive knee
# (1.78), which the committed policy walks. The safety window follows the peak joint torque (86.25 N·m), so a policy
# trained on this reading is refused by an agent driving the direct-drive robot, and the other way round.
extends: tiangou
description: Tiangou heavy wheel-legged robot, legged mode, knee geared 1.5:1 (a reading beyond the paper)
transmission: [1.0, 1.0, 1.5]
