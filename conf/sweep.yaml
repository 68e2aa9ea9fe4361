# CAR parameter sweep (`tiangou sweep`, and the nightly deployment in prefect.yaml).
# Each grid is tried one parameter at a time around conf/retarget.yaml's values.
gaits: [Trot, Pace]
variant: car
grids:
  contact_eps: [0.02, 0.03, 0.04]   # [m] stance threshold (paper 0.03)
  alpha: [0.1, 0.18, 0.3]           # root position EMA (paper 0.18)
  beta: [0.1, 0.2, 0.4]             # root orientation slerp (paper 0.2)
  eta: [0.06, 0.12, 0.25]           # joint low-pass (paper 0.12)
