# Tabular ML-IRL (grid world only). Budget: reward iterations.
default:
  lr: 0.1
  policy_backups: 5
  iterations_per_call: 10
  run: {total_steps: 300, eval_every: 50}
