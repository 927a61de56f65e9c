# TRRO (grid world only). step: bound (the slides' constant C; monotone but slow) or adaptive (PIRO's mu).
# Settings: TRROConfig (algorithms/tabular/trro.py). Budget: reward iterations.
default:
  run: {total_steps: 300, eval_every: 50}
