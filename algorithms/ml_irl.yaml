# ML-IRL (reference: Cloud0723/ML-IRL configs/samples/agents/*.yml). SAC settings come from the
# task spec (reference IRL block: lr 1e-3, batch 100, alpha 0.2 fixed).
default:
  reward_input: sa          # ML_SA; "s" for the state-only ML_S
  reward_hidden_sizes: [64, 64]
  reward_lr: 1.0e-4
  reward_weight_decay: 1.0e-3
  reward_beta1: 0.9
  reward_clamp: 10.0
  policy_steps: 5000        # 5 x T env steps per iteration
  agent_trajs: 10
  reward_steps: 1
Pendulum-v1:   # cheap-task settings (learning tests): faster reward learning
  reward_lr: 1.0e-3
  policy_steps: 1000
  agent_trajs: 5
InvertedPendulum-v4:
  policy_steps: 1000
  agent_trajs: 2
Ant-v4: {reward_hidden_sizes: [128, 128]}
Humanoid-v4: {reward_hidden_sizes: [128, 128], reward_beta1: 0.0}
AdroitHandPen-v1: {reward_hidden_sizes: [256, 256], reward_lr: 3.0e-5, agent_trajs: 10, policy_steps: 1000}
AntMaze_UMazeDense-v4: {reward_hidden_sizes: [128, 128], policy_steps: 3500}
AntMaze_MediumDense-v4: {reward_hidden_sizes: [128, 128]}
AntMaze_LargeDense-v4: {reward_hidden_sizes: [128, 128]}
