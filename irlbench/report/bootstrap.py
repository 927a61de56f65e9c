"""rliable's interval estimates, one seeded bootstrap per method (or per pair of methods).

`rly.get_interval_estimates` over a dict draws every entry from one generator in turn, so a method's CI moved
whenever another method joined the table (issue 50's note: GAIL's upper bound 0.938 with four methods, 0.905
with six). Here each entry gets a generator seeded from the table's seed and its own name: its CI depends on
its own scores only.
"""

from __future__ import annotations

import zlib
from collections.abc import Callable, Mapping

import numpy as np


def entry_seed(seed: int, name: str) -> int:
    """The bootstrap seed of one entry: the same for a name and table seed in every table."""
    return (seed * 1_000_003 + zlib.crc32(name.encode())) % 2**32


def _per_entry(scores: Mapping, estimate: Callable[[dict], tuple[dict, dict]], seed: int
               ) -> tuple[dict[str, np.ndarray], dict[str, np.ndarray]]:
    """`estimate` on each entry alone, numpy's global generator seeded for it (rliable's StratifiedBootstrap
    draws its indices there; its random_state reaches only arch's unused one) and restored afterwards."""
    point, interval = {}, {}
    saved = np.random.get_state()
    try:
        for name, value in scores.items():
            np.random.seed(entry_seed(seed, name))
            p, i = estimate({name: value})
            point[name], interval[name] = p[name], i[name]
    finally:
        np.random.set_state(saved)
    return point, interval


def interval_estimates(scores: Mapping, func: Callable[..., np.ndarray], reps: int, seed: int = 0
                       ) -> tuple[dict[str, np.ndarray], dict[str, np.ndarray]]:
    """(point, interval) as rly.get_interval_estimates returns them, each entry bootstrapped on its own."""
    from rliable import library as rly

    return _per_entry(scores, lambda one: rly.get_interval_estimates(one, func, reps=reps), seed)


def performance_profiles(scores: Mapping, taus: np.ndarray, reps: int, seed: int = 0
                         ) -> tuple[dict[str, np.ndarray], dict[str, np.ndarray]]:
    """(profiles, CIs) as rly.create_performance_profile returns them, each method bootstrapped on its own."""
    from rliable import library as rly

    return _per_entry(scores, lambda one: rly.create_performance_profile(one, taus, reps=reps), seed)
