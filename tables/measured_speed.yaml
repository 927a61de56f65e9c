# written by `irlbench bench --speed`: SAC env steps/s per task on this machine
env_steps_per_s:
  InvertedPendulum-v4: 697.4
  Pendulum-v1: 1039.6
  Hopper-v4: 204.8
  Walker2d-v4: 235.7
  HalfCheetah-v4: 297.4
  Ant-v4: 267.7
  Humanoid-v4: 181.8
  GridWorld-v0: 1146.2
  PendulumHeavy-v1: 1438.3
  LunarLanderContinuous-v3: 174.2
  LunarLanderWind-v3: 171.7
  AntMaze_UMazeDense-v4: 133.6
  AntMaze_MediumDense-v4: 131.0
  AntMaze_LargeDense-v4: 133.9
  AdroitHandPen-v1: 125.7
  AntHeading-v0: 146.1
machine: x86_64
commit: ce9f3a5b116d80300cf21e2245eaa36eee648b28-dirty
versions:
  python: 3.11.7
  irlbench: 0.1.0
  torch: 2.13.0+cpu
  numpy: 2.4.6
  gymnasium: 1.4.0
  mujoco: 3.3.7
  stable-baselines3: 2.9.2
  minari: 0.5.4
