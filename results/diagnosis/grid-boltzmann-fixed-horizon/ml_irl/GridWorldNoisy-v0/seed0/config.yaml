algo: ml_irl
task: GridWorldNoisy-v0
seed: 0
algorithm:
  reward_input: sa
  reward_hidden_sizes:
  - 64
  - 64
  reward_activation: relu
  reward_first_linear: false
  reward_clamp: 10.0
  reward_lr: 0.0001
  reward_weight_decay: 0.001
  reward_beta1: 0.9
  policy_steps: 250
  agent_trajs: 10
  collect_ignore_done: false
  fixed_horizon: true
  agent_pair_offbyone: false
  lfo: false
  reward_steps: 1
sac:
  hidden_sizes:
  - 64
  - 64
  activation: relu
  lr: 0.001
  actor_lr: null
  alpha_lr: null
  batch_size: 64
  gamma: 0.9
  tau: 0.005
  alpha: 0.2
  learn_alpha: true
  target_entropy: null
  decoupled_entropy: true
  buffer_size: 1000000
  learning_starts: 500
  random_warmup: true
  update_every: 1
  gradient_steps: 1
  n_critics: 2
  critic_layer_norm: false
  manual_gradients: true
  precision: fp32
run:
  total_steps: 20000
  eval_every: 2000
  eval_episodes: 20
  n_expert_trajs: 25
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
  name: GridWorldNoisy-v0
  summary: The 7x7 grid with demos from a Boltzmann-rational (soft-optimal, temperature
    0.75) demonstrator
  gym_id: irlbench/GridWorld-v0
  env_kwargs:
    size: 7
    slip: 0.0
    gamma: 0.9
    observation: onehot
  horizon: 50
  total_steps: 20000
  eval_every: 2000
  eval_episodes: 20
  n_expert_trajs: 25
  demo_selection: {}
  sac:
    hidden_sizes:
    - 64
    - 64
    lr: 0.001
    batch_size: 64
    learning_starts: 500
    gamma: 0.9
    decoupled_entropy: true
  expert:
    algo: exact
    steps: 1000000
    eval_every: 10000
    eval_episodes: 5
    confirm_episodes: 0
    n_demos: 50
    deterministic_demos: false
    state_dtype: float64
    demo_storage: arrays
    target_return: null
    sac: {}
    ppo: {}
    warm_start: null
    walker: null
    temperature: 0.75
  obs_labels: []
  paper_expert_return: null
  actions: discrete
