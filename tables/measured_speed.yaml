# written by `irlbench bench --speed`: SAC env steps/s per task on this machine
env_steps_per_s:
  InvertedPendulum-v4: 493.4
  Pendulum-v1: 539.7
  Hopper-v4: 152.7
  Walker2d-v4: 188.2
  HalfCheetah-v4: 181.9
  Ant-v4: 193.8
  Humanoid-v4: 115.8
  GridWorld-v0: 644.4
  PendulumHeavy-v1: 794.9
  LunarLanderContinuous-v3: 104.8
  LunarLanderWind-v3: 91.1
  AntMaze_UMazeDense-v4: 81.8
  AntMaze_MediumDense-v4: 88.7
  AntMaze_LargeDense-v4: 92.3
  AdroitHandPen-v1: 85.4
machine: x86_64
commit: 15d2f1c755401f6fe8f558e0b4686777f8825286
versions:
  python: 3.11.7
  irlbench: 0.1.0
  torch: 2.13.0+cpu
  numpy: 2.4.6
  gymnasium: 1.4.0
  mujoco: 3.3.7
  stable-baselines3: 2.9.2
  minari: 0.5.4
