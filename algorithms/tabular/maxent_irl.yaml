# Tabular MaxEnt IRL (grid world only). Budget: reward iterations. Settings: MaxEntConfig (algorithms/tabular/maxent_irl.py).
default:
  run: {total_steps: 300, eval_every: 50}
