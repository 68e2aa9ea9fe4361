"""The Go1 log schema: what a real Go1 records, plus what only a simulator knows.

One row per sample, flat columns (documented in ``data/README.md``):

- ``t`` [s], ``tick`` (uint32, the controller's counter like Unitree's LowState.tick)
- ``imu_qw, imu_qx, imu_qy, imu_qz``: IMU orientation, Unitree order (w, x, y, z)
- ``gyro_x..z`` [rad/s] and ``acc_x..z`` [m/s²] in the IMU (base) frame; acc is specific force
  (reads +9.81 on z when still)
- ``q_<leg>_<joint>`` [rad], ``dq_<leg>_<joint>`` [rad/s], ``tau_<leg>_<joint>`` [N·m] (tau_est), legs in
  Unitree order FR, FL, RR, RL, joints hip, thigh, calf
- ``foot_force_<leg>`` [N]: foot contact sensor (normal force)

Simulator ground truth (optional in a real log; absent base position is estimated on ingest):

- ``base_x, base_y, base_z`` [m], ``base_vx, base_vy, base_vz`` [m/s] world frame
- ``foot_<leg>_x..z`` [m] world frame, ``contact_<leg>`` (bool)
- ``gait`` (str), ``cmd_vx, cmd_vy`` [m/s] body frame, ``cmd_yaw_rate`` [rad/s]
"""

from __future__ import annotations

LEGS = ("FR", "FL", "RR", "RL")
JOINTS = ("hip", "thigh", "calf")

IMU_QUAT = ["imu_qw", "imu_qx", "imu_qy", "imu_qz"]
GYRO = ["gyro_x", "gyro_y", "gyro_z"]
ACC = ["acc_x", "acc_y", "acc_z"]
Q = [f"q_{leg}_{j}" for leg in LEGS for j in JOINTS]
DQ = [f"dq_{leg}_{j}" for leg in LEGS for j in JOINTS]
TAU = [f"tau_{leg}_{j}" for leg in LEGS for j in JOINTS]
FOOT_FORCE = [f"foot_force_{leg}" for leg in LEGS]

BASE_POS = ["base_x", "base_y", "base_z"]
BASE_VEL = ["base_vx", "base_vy", "base_vz"]
FOOT_POS = [f"foot_{leg}_{a}" for leg in LEGS for a in "xyz"]
CONTACT = [f"contact_{leg}" for leg in LEGS]
COMMAND = ["cmd_vx", "cmd_vy", "cmd_yaw_rate"]

#: what every Go1 log must carry (a real robot records these)
REQUIRED = ["t", *IMU_QUAT, *Q]
#: what a real log usually carries too
SENSORS = ["tick", *GYRO, *ACC, *DQ, *TAU, *FOOT_FORCE]
#: simulator-only ground truth
GROUND_TRUTH = [*BASE_POS, *BASE_VEL, *FOOT_POS, *CONTACT, "gait", *COMMAND]
#: column order of a written log
ALL = ["t", "tick", *IMU_QUAT, *GYRO, *ACC, *Q, *DQ, *TAU, *FOOT_FORCE, *GROUND_TRUTH]

#: the unit of every numeric column (for the schema document and CLI help)
UNITS = {"t": "s", "tick": "count", **{c: "1" for c in IMU_QUAT}, **{c: "rad/s" for c in GYRO},
         **{c: "m/s^2" for c in ACC}, **{c: "rad" for c in Q}, **{c: "rad/s" for c in DQ},
         **{c: "N*m" for c in TAU}, **{c: "N" for c in FOOT_FORCE}, **{c: "m" for c in BASE_POS},
         **{c: "m/s" for c in BASE_VEL}, **{c: "m" for c in FOOT_POS}, **{c: "bool" for c in CONTACT},
         "gait": "str", "cmd_vx": "m/s", "cmd_vy": "m/s", "cmd_yaw_rate": "rad/s"}
