# f-IRL (reference: twni2016/f-IRL configs/samples/agents/*.yml): state-only reward.
default:
  divergence: fkl           # fkl | rkl | js
  reward_input: s
  reward_hidden_sizes: [64, 64]
  reward_lr: 1.0e-4
  reward_weight_decay: 1.0e-3
  reward_clamp: 10.0
  policy_steps: 5000
  agent_trajs: 10
  disc_hidden_sizes: [128, 128]
  disc_steps: 1200
  disc_batch_size: 800
Pendulum-v1:   # cheap-task settings (learning tests): faster reward learning
  reward_lr: 1.0e-3
  reward_steps: 5
  policy_steps: 1000
  agent_trajs: 5
  disc_steps: 200
InvertedPendulum-v4:
  policy_steps: 1000
  agent_trajs: 2
  disc_steps: 200
Ant-v4: {reward_hidden_sizes: [128, 128]}
