algo: rank_pal
task: FishArena-v0
seed: 1
algorithm:
  reward_input: s
  reward_hidden_sizes:
  - 64
  - 64
  reward_activation: relu
  reward_first_linear: false
  reward_clamp: 10.0
  reward_lr: 0.001
  reward_weight_decay: 0.01
  reward_beta1: 0.9
  policy_steps: 60
  agent_trajs: 1
  collect_ignore_done: false
  fixed_horizon: true
  agent_pair_offbyone: false
  lfo: false
  ranking: auto
  n_interpolations: 6
  shaping: exp-n1
  reward_bound: 10.0
  batch_size: 1024
  max_epochs: 100
  patience: 10
  holdout_fraction: 0.1
  holdout_shuffle: true
  int_targets: false
  epochs: 1
  max_reward_updates: 2000
  pref_weight: 0.3
  pref_levels: 5
  pref_episodes_per_level: 2
  snippet_length: 10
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
  eval_every: 5000
  eval_episodes: 5
  n_expert_trajs: 14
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
  name: FishArena-v0
  summary: 'Real zebrafish tracks (trajectorytools, idtracker.ai) in a 6x6 zone arena:
    behaviour modelling, no true reward'
  gym_id: irlbench/ZoneArena-v0
  env_kwargs:
    source: trajectorytools:trajectories_with_points
    zones: 6
    frame_step: 16
    horizon: 60
    gamma: 0.9
  horizon: 60
  total_steps: 20000
  eval_every: 5000
  eval_episodes: 5
  n_expert_trajs: 14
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
    algo: tracks
    steps: 1000000
    eval_every: 10000
    eval_episodes: 5
    confirm_episodes: 0
    n_demos: 14
    deterministic_demos: false
    state_dtype: float64
    demo_storage: arrays
    target_return: null
    sac: {}
    ppo: {}
    warm_start: null
    walker: null
    temperature: null
  obs_labels: []
  paper_expert_return: null
  actions: discrete
