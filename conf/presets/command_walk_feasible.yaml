# The one-training walking recipe (command_walk) on the feasibility-aware clips (feasible_clips): the clips'
# turns about the body centre, stances at duty 0.7, the body raised 0.10 m with the feet 0.08 m in, and the gravity
# offset from the true centre of mass. `tiangou run transfer --preset command_walk_feasible`.
# Measured from a cold cache at seed 0 (45:11 on 2 cores; docs/training.md, "The one-training recipe on the
# feasible clips"): 7 of 18 walked checkpoints survive the sequence in PyBullet (1 of 18 on the printed clips), and
# the pick's iteration 520 survives every robustness walk and holds 15 of 18 switches, but trots forward at 0.558
# of 0.9 m/s.
extends: [command_walk, feasible_clips]
