# AIRL (reference: imitation's airl.py / tuned AIRL). All settings are AIRLConfig's (algorithms/adversarial/airl.py).
# InvertedPendulum-v4: the SAC-based AIRL reference's temperature (f-IRL's rl_swiss baseline runs AIRL at reward
# scale 1, i.e. SAC temperature 1: D = exp f / (exp f + pi) assumes the soft-optimal policy at temperature 1) and its
# gradient penalty of 4. Measured at c16bd5f (10 demos, 10 episodes every 2000 steps), seeds 0/1/2: 1.00 from
# 14k / 12k / 10k on to the task's 20k; to 30k s1 and s2 hold 1.00, s0 dips once (0.33 at 26k). The schedule
# below it swings on this task (s1 0.12-1.00 from 11k on). Not Pendulum-v1: temperature 1 does not learn it
# (-0.24 / -0.38 / -0.04 at 20k). Issue 20's note has the curves.
InvertedPendulum-v4: {grad_penalty: 4.0, sac: {alpha: 1.0, learn_alpha: false}}
