algo: sqil
task: FishArena-v0
seed: 0
algorithm:
  expert_fraction: 0.5
  expert_reward: 1.0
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
