"""Episodes as data: the demos (in memory, on disk, replayed in the simulator), the policy file, and the one
evaluator (deterministic episodes on the true reward), which the expert pipeline and the trainer share."""
