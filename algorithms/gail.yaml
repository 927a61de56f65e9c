default:
  reward_type: gail       # -log(1-D): comparable with imitation / the PIRO authors' GAIL runs
  disc_hidden_sizes: [256, 256]
  disc_lr: 3.0e-4
  disc_batch_size: 256
  disc_every: 1000        # SAC updates between discriminator rounds
  disc_steps: 8
  agent_window: 10000     # discriminate against recent agent behaviour
  absorbing: false
