# DAgger (reference: imitation's dagger.py; tuned seals-Hopper: ExponentialBetaSchedule(0.7), BC batch 16).
default:
  beta_schedule: linear     # imitation's default LinearBetaSchedule(15)
  beta_rounds: 15
  round_steps: 500
  bc_updates: 500
  batch_size: 64
  lr: 1.0e-3
