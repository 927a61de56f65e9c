# Tabular MaxEnt IRL (grid world only). Budget: reward iterations.
default:
  lr: 0.1
  iterations_per_call: 10
  expert_occupancy: demos
  run: {total_steps: 300, eval_every: 50}
