# The `make demo` suite: six imitation methods of five families that learn Pendulum-v1 from its committed
# demos within minutes here. Budgets and evaluation are the pins' (irlbench/suite/pins.py: where both seeds reach
# >= 0.8 expert-normalised, under two roundings), so every cell of the demo table is a pinned, CI-checked
# score. InvertedPendulum-v4 is not in the demo: at a few minutes' budget BC and DAgger learn it, but rank-PAL
# does not hold it (<= 0.28 at 20k) and DAC, AIRL and GAIL, which do (GAIL since issue 49's reference reward
# net), take ~400 s per 20k-step run on one core.
description: "Demo: six imitation methods on Pendulum-v1 from its committed expert demos, at the pins' budgets"
algos: [bc, dagger, gail, rank_pal, iq_learn, mm]
tasks: [Pendulum-v1]
seeds: [0, 1]
steps: {bc: 2000, dagger: 2000, gail: 9000, rank_pal: 8000, iq_learn: 6000, mm: 11000}
overrides:
  default: {run: {eval_every: 1000, eval_episodes: 3}}
  rank_pal: {patience: 1}     # as table1 runs it (the reference CLI's --irl_epochs default)
