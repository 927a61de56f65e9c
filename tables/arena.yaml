# Issue 24, part 3 (actions Discrete(5) since issue 52): behaviour modelling on real trajectories (the PIRO talk's meerkat study; its data are not
# public). FishArena-v0: 15 tracked juvenile zebrafish shipped in the `trajectorytools` package (GPLv3;
# envs/arena.py), a 6x6 zone arena, one 60-step episode per fish (14 episodes). Each method learns from the 14
# real episodes; `irlbench table arena` writes tables/arena_visitation.{md,tex,csv} (the weighted mean error of
# each final policy's regional visitation map against the fish's, with two exact reference policies) and the
# maps as a figure (tables/arena_visitation_FishArena-v0.png). Every method that runs the discrete arena (issue
# 52): the talk's Figure 13 methods, the other deep ones (DAC, rank-game, SQIL, PIRO as released) and the tabular
# reward learners, which solve the arena's MDP exactly. Left out: FILTER (its resets need simulator states), CSIL
# (no discrete form) and DAgger (it queries an expert policy; the arena's demonstrators are real fish).
# Budgets: the task spec's (20k env steps) for deep methods, each YAML's for the tabular ones.
description: "Behaviour modelling: zone visitation of each method's policy against 14 real zebrafish episodes"
algos: [maxent_irl, ml_irl_tabular, trro, apprenticeship, piro, ml_irl, airl, gail, f_irl, iq_learn, mm, hype,
        p2il, bc, dac, rank_pal, rank_ral, sqil, piro_released]
tasks: [FishArena-v0]
seeds: [0, 1]
# IQ-Learn and P2IL at half the task's budget: their critic losses run ~5x slower per step than SAC here (issue 25)
steps: {iq_learn: 10000, p2il: 10000}
scales:
  smoke:
    steps: {default: 1000}
    seeds: [0]
