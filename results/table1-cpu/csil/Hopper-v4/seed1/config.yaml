algo: csil
task: Hopper-v4
seed: 1
algorithm:
  bc_steps: 25000
  bc_lr: 0.001
  bc_batch_size: 256
  critic_pretrain_steps: 5000
  critic_pretrain_lr: 0.0001
  reward_scaling: 1.0
  refine_reward: true
  refine_scale: 1.0
  reward_lr: 0.001
  policy: stationary
  bottleneck: 12
  n_features: 256
  prior_variance: 0.75
  grad_norm_scale: 1.0
sac:
  hidden_sizes:
  - 256
  - 256
  activation: elu
  lr: 0.0003
  actor_lr: null
  alpha_lr: null
  batch_size: 256
  gamma: 0.99
  tau: 0.005
  alpha: 0.01
  learn_alpha: false
  target_entropy: null
  buffer_size: 1000000
  learning_starts: 10000
  random_warmup: false
  update_every: 1
  gradient_steps: 1
  n_critics: 2
  critic_layer_norm: true
  manual_gradients: true
  precision: fp32
run:
  total_steps: 200000
  eval_every: 25000
  eval_episodes: 10
  n_expert_trajs: 1
  deterministic_eval: true
  checkpoint_every: null
  demos: null
  keep_best: false
  divergence_bound: null
  divergence_patience: null
  tensorboard: false
  demo_actions: null
  chunk: 1000
task_spec:
  name: Hopper-v4
  summary: MuJoCo one-legged hopper, 1000 steps, terminates when it falls
  gym_id: null
  env_kwargs: {}
  horizon: 1000
  total_steps: 1000000
  eval_every: 25000
  eval_episodes: 10
  n_expert_trajs: 10
  demo_selection:
    full_length: true
  sac:
    lr: 0.001
    batch_size: 100
    alpha: 0.2
    learn_alpha: false
    learning_starts: 1000
  expert:
    algo: sac
    steps: 1000000
    eval_every: 10000
    eval_episodes: 5
    confirm_episodes: 25
    n_demos: 25
    deterministic_demos: true
    state_dtype: float64
    demo_storage: arrays
    target_return: 3450.0
    sac:
      hidden_sizes:
      - 256
      - 256
      lr: 0.001
      batch_size: 100
      alpha: 0.2
      learn_alpha: false
      learning_starts: 1000
    ppo: {}
    warm_start: null
    walker: null
    temperature: null
  obs_labels: []
  paper_expert_return: 3632.8
