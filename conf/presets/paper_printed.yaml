# Retargeting with every open equation of the paper read as printed (docs/retarget_readings.md):
# Eq. 9/10 constants weight the new value, Eq. 7 locks to the previous FK foot (Algorithm 1's prev_toe_fk),
# Eq. 8 adds the hip-relative increment, and the IK is GenLoco's one-call baseline seeded by the previous
# frame with abduction zeroed. A reading of the ablation (retarget.ablation.readings) and a preset.
retarget:
  rs: {weight: new}
  jl: {weight: new}
  cc: {reference: previous_fk}
  hz: {mode: hip_increment}
  ik: {backend: genloco, seed: previous, zero_abduction: true}
