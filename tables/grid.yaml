# Issue 24, part 2: what each reward learner recovers on the 7x7 grid, whose true reward (state-only, -distance
# to the goal) is known exactly. Since issue 52 the grid's actions are Discrete(5) (the deep methods: the discrete SAC
# or the soft-Q agent, rewards on (s, one-hot a)); the runs before it, through a 2-D box, are in git history.
# Every method that learns a reward, tabular and deep, from the grid's committed
# demos (25 of them): the optimal expert's (GridWorld-v0); the scale `boltzmann` runs the paper's noisy-expert
# case on a Boltzmann-rational demonstrator's (GridWorldNoisy-v0, temperature 0.75). `irlbench table grid
# [--scale boltzmann]` writes the imitation table and tables/grid[-boltzmann]_recovery.{md,tex,csv,png,pdf}:
# EPIC on (s, a, s') first, then the true
# return of the policy optimal for each final reward, planned exactly, in the training MDP, from the far
# start and under slip 0.2. Budgets: the task spec's (20k env steps) for deep methods, each YAML's for the
# tabular ones. FILTER is left out: its resets to expert states need simulator states, which the grid demos
# do not carry (the sweep skips it there). CSIL is left out for its cost: its 1000-step smoke run on the grid
# was still in its BC and critic pretraining (10k + 5k steps, batch 256) after 13 min of CPU (2.5 GB resident),
# where every other deep method took 1.4-11 s (issue 25).
description: "Reward recovery on the 7x7 grid world: EPIC of the final learned reward to the truth and the true
  return of the policy optimal for it; 25 demos of the optimal expert (scale boltzmann: of a Boltzmann-rational
  demonstrator, T 0.75); 2 seeds"
algos: [maxent_irl, ml_irl_tabular, trro, apprenticeship, ml_irl, piro, piro_released, f_irl, rank_pal, rank_ral,
        airl, gail, dac, iq_learn, p2il, mm, hype]
tasks: [GridWorld-v0]
seeds: [0, 1]
scales:
  # the paper's noisy-expert case: the Boltzmann demonstrator's demos; every method of the default scale (on the
  # Discrete(5) grid each deep run takes ~1-3 min here; through the 2-D box IQ-Learn, P2IL, DAC, rank-RAL and
  # HyPE took 5-8 min and were left out)
  boltzmann:
    tasks: [GridWorldNoisy-v0]
  smoke:
    tasks: [GridWorld-v0]
    steps: {default: 1000}
    seeds: [0]
