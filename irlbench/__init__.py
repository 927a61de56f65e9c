"""irlbench: one benchmark for inverse RL and imitation learning."""

__version__ = "0.1.0"
