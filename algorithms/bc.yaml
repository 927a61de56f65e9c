# Behavioural cloning. `default` applies to every task; a block named after a task overrides it.
# `run:` changes the trainer budget; BC is offline, so its budget counts gradient updates.
default:
  hidden_sizes: [256, 256]
  activation: relu
  lr: 1.0e-3
  batch_size: 256
  ent_weight: 1.0e-3    # imitation's default
  l2_weight: 0.0
  updates_per_iteration: 500
  run: {total_steps: 10000, eval_every: 1000}

Hopper-v4:
  run: {total_steps: 50000, eval_every: 5000}
