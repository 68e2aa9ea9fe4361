# Paper preset: the budgets of the paper (for bigger machines).
run: {seed: 0}
