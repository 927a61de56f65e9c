# clipped_gail's settings: the format of irlbench's algorithms/<algo>.yaml (a default block, then per-task
# blocks); only what differs from the config's defaults.
default:
  reward_clip: 5.0
  disc_every: 1000
  disc_steps: 8
Pendulum-v1: {reward_clip: 3.0}
