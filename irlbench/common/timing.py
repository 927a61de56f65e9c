"""Wall-clock time per phase of a training loop (policy updates, env steps, rollouts, reward steps), so no
phase hides: the IRL loop reports them in its metrics and `irlbench bench` prints them."""

from __future__ import annotations

import time
from collections import defaultdict
from collections.abc import Callable, Iterator
from contextlib import contextmanager


class PhaseTimes:
    def __init__(self):
        self.seconds: dict[str, float] = defaultdict(float)

    @contextmanager
    def phase(self, name: str) -> Iterator[None]:
        """Time the block as phase `name` (seconds add up per phase)."""
        start = time.perf_counter()
        try:
            yield
        finally:
            self.seconds[name] += time.perf_counter() - start

    def timed(self, name: str, fn: Callable) -> Callable:
        """fn, with the time of every call added to phase `name`."""
        def wrapper(*args, **kwargs):
            with self.phase(name):
                return fn(*args, **kwargs)
        return wrapper

    def pop(self) -> dict[str, float]:
        """{'time_<phase>_s': seconds} since the last pop."""
        out = {f"time_{k}_s": v for k, v in self.seconds.items()}
        self.seconds.clear()
        return out


def human_duration(hours: float) -> str:
    """'3.2 h' or, under an hour, '12 min' (a '0.0 h' estimate tells nothing)."""
    return f"{hours:.1f} h" if hours >= 1 else f"{max(1, round(hours * 60))} min"
