# Abbeel & Ng projection method (grid world only). Budget: iterations.
default:
  epsilon: 1.0e-3
  iterations_per_call: 5
  run: {total_steps: 50, eval_every: 10}
