"""The replay buffer of the SAC backend. Stores transitions, never learned rewards.

An IRL method's reward changes every iteration, so rewards are computed when a batch is
sampled (`reward_fn(obs, act, next_obs)`); the environment's reward is kept only so that
expert training (true reward) and diagnostics can use it.
"""

from __future__ import annotations

import torch

from irlbench.common.errors import UserError

FIELDS = ("obs", "act", "next_obs", "env_reward", "terminated")


def available_memory_bytes() -> int | None:
    """MemAvailable of this machine (Linux), or None where it cannot be read."""
    try:
        for line in open("/proc/meminfo"):
            if line.startswith("MemAvailable:"):
                return int(line.split()[1]) * 1024
    except (OSError, ValueError):
        pass
    return None


def check_buffer_fits(obs_dim: int, act_dim: int, capacity: int, setting: str | None = None) -> None:
    """A one-line UserError, before allocating, when `capacity` transitions (a replay buffer, or the agent
    samples of one reward step) would not fit in this machine's free memory."""
    need = int(capacity) * (2 * obs_dim + act_dim + 2) * 4
    free = available_memory_bytes()
    if free is not None and need > 0.8 * free:
        raise UserError(f"{setting or f'sac.buffer_size={int(capacity):,}'} needs ~{need / 2**30:.1f} GiB for this task "
                        f"(obs dim {obs_dim}, action dim {act_dim}); {free / 2**30:.1f} GiB are free")


class ReplayBuffer:
    def __init__(self, obs_dim: int, act_dim: int, capacity: int):
        check_buffer_fits(obs_dim, act_dim, capacity)
        self.capacity = int(capacity)
        self.obs_dim, self.act_dim = obs_dim, act_dim
        # Preallocated once: a 1M-step Hopper buffer is ~100 MB of float32.
        self.obs = torch.zeros(self.capacity, obs_dim)
        self.act = torch.zeros(self.capacity, act_dim)
        self.next_obs = torch.zeros(self.capacity, obs_dim)
        self.env_reward = torch.zeros(self.capacity)
        # 1 only for true terminations; time-limit truncations bootstrap (time-limit masking)
        self.terminated = torch.zeros(self.capacity)
        self.pos = 0
        self.size = 0

    def __len__(self) -> int:
        return self.size

    def add(self, obs, act, env_reward: float, next_obs, terminated: bool) -> None:
        """Store one transition, overwriting the oldest when full."""
        i = self.pos
        self.obs[i] = torch.as_tensor(obs, dtype=torch.float32)
        self.act[i] = torch.as_tensor(act, dtype=torch.float32)
        self.next_obs[i] = torch.as_tensor(next_obs, dtype=torch.float32)
        self.env_reward[i] = float(env_reward)
        self.terminated[i] = float(terminated)
        self.pos = (self.pos + 1) % self.capacity
        self.size = min(self.size + 1, self.capacity)

    def sample_indices(self, batch_size: int, generator: torch.Generator) -> torch.Tensor:
        """batch_size uniform indices into the filled part."""
        if self.size == 0:
            raise RuntimeError("cannot sample from an empty replay buffer")
        return torch.randint(0, self.size, (batch_size,), generator=generator)

    def sample(self, batch_size: int, generator: torch.Generator) -> dict[str, torch.Tensor]:
        """batch_size transitions drawn uniformly (with replacement), as tensors."""
        return self.rows(self.sample_indices(batch_size, generator))

    def rows(self, idx: torch.Tensor) -> dict[str, torch.Tensor]:
        """The transitions at the given indices, as tensors."""
        return {name: getattr(self, name)[idx] for name in FIELDS}

    def recent(self, n: int) -> dict[str, torch.Tensor]:
        """The last n transitions added (oldest first), e.g. the agent samples of one iteration."""
        n = min(n, self.size)
        idx = (torch.arange(self.pos - n, self.pos) % self.capacity)
        return {name: getattr(self, name)[idx] for name in FIELDS}

    def state_dict(self) -> dict:
        """Only the filled part, so a checkpoint is as small as the data."""
        out = {name: getattr(self, name)[: self.size].clone() for name in FIELDS}
        out.update(pos=self.pos, size=self.size, capacity=self.capacity)
        return out

    def load_state_dict(self, state: dict) -> None:
        """Restore what state_dict saved (the capacity must match)."""
        if int(state["capacity"]) != self.capacity:
            raise ValueError(f"buffer capacity mismatch: checkpoint {state['capacity']}, config {self.capacity}")
        n = int(state["size"])
        for name in FIELDS:
            getattr(self, name)[:n] = state[name]
        self.pos, self.size = int(state["pos"]), n

