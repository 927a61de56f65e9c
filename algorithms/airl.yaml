default:
  reward_hidden_sizes: [32]        # g(s, a), as imitation's BasicShapedRewardNet
  potential_hidden_sizes: [32, 32] # h(s)
  disc_lr: 3.0e-4
  disc_batch_size: 256
  disc_every: 1000
  disc_steps: 16                   # imitation's tuned AIRL: 16 discriminator updates per round
  agent_window: 10000
