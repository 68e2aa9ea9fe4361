# The simulated Go1's gait programme (paper §IV: six gaits in sequence on flat ground) plus Stand and
# Backward Trot for the joystick evaluation. offsets = touchdown phase per leg FR, FL, RR, RL [cycles];
# a leg is in stance while (phase - offset) mod 1 < duty. Commands are body-frame.
gaits:
  Stand:         {period: 0.5,  duty: 1.0, offsets: [0.0, 0.0, 0.0, 0.0], seconds: 8.0}
  Pace:          {period: 0.36, duty: 0.5, offsets: [0.0, 0.5, 0.0, 0.5], vx: 0.5, seconds: 8.0}
  Trot:          {period: 0.36, duty: 0.5, offsets: [0.0, 0.5, 0.5, 0.0], vx: 0.8, seconds: 8.0}
  Bound:         {period: 0.36, duty: 0.5, offsets: [0.0, 0.0, 0.5, 0.5], vx: 0.6, seconds: 8.0}
  Canter:        {period: 0.45, duty: 0.6, offsets: [0.6, 0.3, 0.3, 0.0], vx: 0.6, seconds: 8.0}
  Turn Left:     {period: 0.36, duty: 0.5, offsets: [0.0, 0.5, 0.5, 0.0], vx: 0.2, yaw_rate: 0.9, seconds: 8.0}
  Turn Right:    {period: 0.36, duty: 0.5, offsets: [0.0, 0.5, 0.5, 0.0], vx: 0.2, yaw_rate: -0.9, seconds: 8.0}
  Backward Trot: {period: 0.36, duty: 0.5, offsets: [0.0, 0.5, 0.5, 0.0], vx: -0.6, seconds: 8.0}
sequence: [Stand, Pace, Trot, Bound, Canter, Turn Left, Turn Right, Backward Trot]
start_stand_s: 0.5
physics: {hz: 500, log_hz: 100, friction: 0.8, contact_threshold: 5.0, ramp_s: 0.6}
mpc:
  horizon: 10
  dt: 0.03
  solve_every: 0.01
  body_height: 0.28
  mu: 0.6
  fz_max: 160.0
  fz_min: 0.0
  weights: [1.0, 1.0, 10.0, 2.0, 2.0, 50.0, 0.0, 0.0, 0.3, 0.5, 0.5, 0.1, 0.0]
  force_weight: 4.0e-5
swing: {height: 0.08, k_velocity: 0.03, kp: 60.0, kd: 1.5, stance_kd: 0.5, early_contact: 0.75}
