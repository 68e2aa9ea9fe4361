# Paper preset: the budgets of the paper (for bigger machines).
run: {seed: 0}
retarget: {ablation: {seconds: 8.0}}
