# Abbeel & Ng projection method (grid world only). Budget: iterations.
default:
  run: {total_steps: 50, eval_every: 10}
