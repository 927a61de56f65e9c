default:
  reward_type: logit      # DAC's default reward r = D logit
  disc_hidden_sizes: [256, 256]
  disc_activation: tanh
  disc_lr: 1.0e-3
  disc_batch_size: 100
  disc_every: 1           # one discriminator update per env step
  disc_steps: 1
  agent_window: 0         # the whole replay buffer
  grad_penalty: 10.0
  absorbing: true
