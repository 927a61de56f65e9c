"""One run: the trainer loop, the run folder it writes, the reward-recovery logs, and rebuilding a finished run."""
