# The feasibility-aware retargeting options alone (docs/feasibility.md; beyond the paper): turns about the body
# centre, stances stretched to duty 0.7, the body raised until 2-leg stance is within the knees (at most 0.10 m)
# with the feet 0.08 m in, and the gravity offset from the true centre of mass. Put it over another preset:
# `--preset command+feasible_clips`, `--preset command_walk+feasible_clips` (= the preset command_walk_feasible).
retarget:
  root_anchor: centre
  feasibility:
    timing: {enabled: true, duty: 0.7}
    pivot: {enabled: true}
    posture: {enabled: true, raise_m: auto, max_ratio: 0.7, max_raise_m: 0.10, inset_m: 0.08}
    speed: {mode: none}
env:
  gravity_offset_share: com
