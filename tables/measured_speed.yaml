# written by `irlbench bench --speed`: SAC env steps/s per task on this machine
env_steps_per_s:
  InvertedPendulum-v4: 289.7
machine: x86_64
commit: aa66fc5cbca14b84f11b02efa284f95c37a7ff89-dirty
versions:
  python: 3.11.7
  irlbench: 0.1.0
  torch: 2.13.0+cpu
  numpy: 2.4.6
  gymnasium: 1.4.0
  mujoco: 3.3.7
  stable-baselines3: 2.9.2
  minari: 0.5.4
