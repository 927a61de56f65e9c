algo: p2il
task: Hopper-v4
seed: 4
algorithm:
  chi_alpha: 0.5
  use_target: true
  tau: 0.08
  regularize: true
  critic_steps: 1
  objective: sil_port
  reward_hidden_sizes:
  - 256
  - 256
  reward_lr: 0.0003
sac:
  hidden_sizes:
  - 256
  - 256
  activation: relu
  lr: 0.0003
  actor_lr: 3.0e-05
  alpha_lr: null
  batch_size: 256
  gamma: 0.99
  tau: 0.005
  alpha: 0.01
  learn_alpha: false
  target_entropy: null
  buffer_size: 1000000
  learning_starts: 1280
  random_warmup: true
  update_every: 1
  gradient_steps: 1
  n_critics: 1
  critic_layer_norm: false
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
