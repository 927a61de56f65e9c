"""The expert pipeline: train an expert on the true reward (SAC or PPO; scripted, exact and tracked experts),
roll out its demos, keep them (`irlbench expert`)."""
