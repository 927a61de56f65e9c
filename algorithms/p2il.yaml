# P2IL (reference: lviano/P2IL deep_PPIL README: value_expert loss, chi, actor_lr 3e-5, critic_lr 3e-4, init_temp 0.01).
default:
  tau: 0.08
  chi_alpha: 0.5
  critic_steps: 1           # reference: 20 critic/reward steps per actor step
  reward_lr: 3.0e-4
  sac: {alpha: 0.01, learn_alpha: false, n_critics: 1, lr: 3.0e-4, batch_size: 256, learning_starts: 1280}
