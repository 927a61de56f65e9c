# Tabular ML-IRL (grid world only). Budget: reward iterations. Settings: TabularMLIRLConfig.
default:
  run: {total_steps: 300, eval_every: 50}
