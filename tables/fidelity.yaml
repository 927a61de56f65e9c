# Issue 20's evidence on a terminating MuJoCo task: the methods whose termination handling was fixed
# (AIRL: bound-aware log pi, absorbing states; DAC: the reference's absorbing-state target; f-IRL and
# rank-PAL: the references' fixed-horizon reward samples, SAC on the terminating env), 3 seeds at 100k env
# steps on Hopper-v4 with the task's 10 committed demos. The `terminating` scale runs f-IRL and rank-PAL on
# the raw terminating env only (`fixed_horizon: false`), the form before the fix. The first fixed-horizon
# form (SAC in padded episodes too) is in results/diagnosis/fidelity-fh-sac-padded.
# Methods run at irlbench's defaults (algorithms/*.yaml), not table1's paper settings: e.g. rank-PAL's patience
# is 10 epochs here, 1 in table1 (the reference CLI's --irl_epochs).
# `irlbench sweep --suite tables/fidelity.yaml`.
description: "Termination handling on Hopper-v4: final deterministic return (10 episodes), 100k env steps,
  10 demos, 3 seeds"
algos: [airl, dac, f_irl, rank_pal]
tasks: [Hopper-v4]
seeds: [0, 1, 2]
steps: {default: 100000}
overrides:
  default: {run: {eval_every: 10000, eval_episodes: 10}}
scales:
  terminating:
    algos: [f_irl, rank_pal]
    overrides: {default: {fixed_horizon: false}}
