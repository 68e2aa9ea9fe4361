# A reading of Tiangou beyond the paper: its knee (calf) joints geared 1.5:1, the rest as conf/robots/tiangou.yaml.
# The paper gives one figure, 57.5 N·m, and does not say whether a joint is geared. At 57.5 N·m direct drive no gait
# carries 40 kg (docs/feasibility.md); 1.5:1 at the knee is the smallest ratio under which the forward trot's p95
# calf torque with 40 kg is within the limit (calf peak 86.25 N·m). The safety window follows (the peak joint
# torque), so a policy trained on this reading is refused by an agent driving the direct-drive robot.
extends: tiangou
description: Tiangou heavy wheel-legged robot, legged mode, knee geared 1.5:1 (a reading beyond the paper)
transmission: [1.0, 1.0, 1.5]
