# TRRO (grid world only). step: bound (the slides' constant C; monotone but slow) or adaptive (PIRO's mu).
default:
  step: adaptive
  lr: 0.1
  reward_steps: 5
  iterations_per_call: 10
  run: {total_steps: 300, eval_every: 50}
