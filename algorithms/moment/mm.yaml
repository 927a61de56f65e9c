# MM (reference: jren03/garage model_free_irl.py, config/algorithm/mm.yaml).
# Method settings are MomentConfig's (algorithms/moment/core.py); below, the per-task deviations (policy_steps: garage's train_every).
Pendulum-v1: {policy_steps: 1000}
InvertedPendulum-v4: {policy_steps: 1000, agent_trajs: 2}
Walker2d-v4: {policy_steps: 10000}
Ant-v4: {policy_steps: 10000}
Humanoid-v4: {policy_steps: 10000}
# The discrete tasks at the reference's rule, train_every = 5 x T on Hopper (5000 = 5 x 1000; T: the task's horizon).
# The default 5000 left 4 f-steps in the grid's 20k env steps: seed 0's return 0.36 normalised, at 5 x T 0.98 (issue 52).
GridWorld-v0: {policy_steps: 250}
GridWorldNoisy-v0: {policy_steps: 250}
FishArena-v0: {policy_steps: 300}
CartPole-v1: {policy_steps: 2500}
