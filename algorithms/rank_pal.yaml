# rank-game PAL (reference: hari-sikchi/rank-game configs/*.yml, LfO script defaults).
default:
  ranking: auto             # vanilla | auto | pref
  reward_input: s           # state-only (learning from observation); sa for state-action rewards
  reward_hidden_sizes: [64, 64]
  reward_lr: 1.0e-3
  reward_weight_decay: 1.0e-2
  reward_bound: 10.0
  reward_clamp: 10.0
  shaping: exp-n1
  n_interpolations: 6
  policy_steps: 1000
  agent_trajs: 1
  batch_size: 1024
  max_epochs: 100
  patience: 10
Pendulum-v1:
  agent_trajs: 5
  policy_steps: 1000
InvertedPendulum-v4:
  agent_trajs: 2
Ant-v4: {shaping: exp-n2}
HalfCheetah-v4: {reward_lr: 1.0e-4}
Humanoid-v4: {reward_lr: 1.0e-4}
