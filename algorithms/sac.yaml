# SAC on the true reward (or, with reward_from, on a frozen learned reward: `irlbench transfer`).
# SAC settings are the task's (envs/tasks.yaml `sac:`), overridable with --set sac.<key>=...
default:
  reward_from: ""
