"""The one SAC backend every SAC-based method trains: the agent and its env stepper (agent.py), the update and its
fused / C++ paths (update.py, flat.py, native.py), the networks, the replay buffer, and the process settings
(runtime.py)."""
