# written by `irlbench bench --speed`: SAC env steps/s per task on this machine
env_steps_per_s:
  InvertedPendulum-v4: 286.7
  Pendulum-v1: 289.0
  Hopper-v4: 128.0
  Walker2d-v4: 140.5
  HalfCheetah-v4: 158.8
  Ant-v4: 149.6
  Humanoid-v4: 95.9
  GridWorld-v0: 273.7
machine: x86_64
commit: 77a59d58a26e5ac4ff117fdb593fc955ed999421
versions:
  python: 3.11.7
  irlbench: 0.1.0
  torch: 2.13.0+cpu
  numpy: 2.4.6
  gymnasium: 1.4.0
  mujoco: 3.3.7
  stable-baselines3: 2.9.2
  minari: 0.5.4
