# The `make demo` suite: methods that learn the cheap tasks from committed demos within minutes here
# (budgets from their learning tests). Under 10 minutes on 2 cores with 2 workers.
description: "Demo: cheap tasks from committed expert demos"
algos: [bc, dagger, gail, rank_pal]
tasks: [Pendulum-v1, InvertedPendulum-v4]
seeds: [0, 1]
steps: {bc: 5000, dagger: 2000, gail: 6000, rank_pal: 3000}
overrides:
  gail: {run: {eval_every: 1000, eval_episodes: 5}}
  rank_pal: {run: {eval_every: 1000, eval_episodes: 5}}
  dagger: {run: {eval_every: 500, eval_episodes: 5}}
