# MM (reference: jren03/garage model_free_irl.py, config/algorithm/mm.yaml).
default:
  policy_steps: 5000        # train_every (Hopper); Walker2d/Ant/Humanoid: 10000
  agent_trajs: 4
  f_hidden_sizes: [256, 256]
  f_lr: 8.0e-4              # k-th f-step: f_lr / k
  f_batch_size: 4096
  gp_weight: 10.0
  gp_target: 0.4
  optimistic: true          # OAdam


Pendulum-v1: {policy_steps: 1000, agent_trajs: 4}
InvertedPendulum-v4: {policy_steps: 1000, agent_trajs: 2}
Walker2d-v4: {policy_steps: 10000}
Ant-v4: {policy_steps: 10000}
Humanoid-v4: {policy_steps: 10000}
