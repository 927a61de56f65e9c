# AIRL (reference: imitation's airl.py / tuned AIRL). All settings are AIRLConfig's (algorithms/adversarial/airl.py).
# InvertedPendulum-v4: the SAC-based AIRL reference's temperature (f-IRL's rl_swiss baseline runs AIRL at reward
# scale 1, i.e. SAC temperature 1: D = exp f / (exp f + pi) assumes the soft-optimal policy at temperature 1) and its
# gradient penalty of 4. Measured at c16bd5f (10 demos, 10 episodes every 2000 steps), seeds 0/1/2: 1.00 from
# 14k / 12k / 10k on to the task's 20k; to 30k s1 and s2 hold 1.00, s0 dips once (0.33 at 26k). The schedule
# below it swings on this task (s1 0.12-1.00 from 11k on). Not Pendulum-v1: temperature 1 does not learn it
# (-0.24 / -0.38 / -0.04 at 20k). Issue 20's note has the curves.
InvertedPendulum-v4: {grad_penalty: 4.0, sac: {alpha: 1.0, learn_alpha: false}}
# Pendulum-v1: one discriminator step per SAC step (rl_swiss's off-policy AIRL alternates them 1:1) on the last
# 1000 agent rows, at the learned temperature. airl.yaml's default schedule (16 steps every 1000 on 10,000 rows)
# does not learn it: its agent rows are improbable under the current policy, so log pi decides the logit (the
# module docstring). Measured at 9356948 (10 demos, 10 episodes every 2000 steps), seeds 0-4: 0.95 / 0.93 / 0.93
# / 0.95 / 0.94 at the task's 20k; from 20k to 40k the lowest evaluation is 0.86 / 0.81 / 0.91 / 0.93 / 0.94.
# Temperature 1 with a gradient penalty of 4 (InvertedPendulum's block) holds 0.92-0.95 from 26k on but misses
# the budget (seed 2: 0.66 at 20k). AIRL's pin runs this schedule (irlbench/suite/pins.py). Issue 20's note has the
# curves.
Pendulum-v1: {disc_every: 1, disc_steps: 1, agent_window: 1000}
