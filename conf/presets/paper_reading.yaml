# Retargeting under the reading of the paper that reproduces its ablation best on the platform's MPC data
# (the reproduction table in README.md; docs/retarget_readings.md): as printed (paper_printed), except that
# alpha, beta and eta weight the previous value ("smaller values ... ensure a quick response") and the
# GenLoco IK starts from the rest pose, so warm start decides where the solver starts.
retarget:
  rs: {weight: previous}
  jl: {weight: previous}
  cc: {reference: previous_fk}
  hz: {mode: hip_increment}
  ik: {backend: genloco, seed: rest, zero_abduction: true}
