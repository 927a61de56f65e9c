"""Algorithm names -> classes, imported lazily so `irlbench list` stays instant."""

from __future__ import annotations

import importlib
from dataclasses import dataclass

from irlbench.errors import UserError, did_you_mean


@dataclass(frozen=True)
class AlgorithmEntry:
    name: str
    target: str  # "module:Class"
    summary: str


ALGORITHMS: dict[str, AlgorithmEntry] = {
    e.name: e
    for e in [
        AlgorithmEntry("bc", "irlbench.algorithms.bc:BC",
                       "Behavioural cloning: Gaussian MLP policy, negative log-likelihood of expert actions"),
    ]
}


def algorithm_names() -> list[str]:
    return sorted(ALGORITHMS)


def get_algorithm_entry(name: str) -> AlgorithmEntry:
    if name not in ALGORITHMS:
        raise UserError(
            f"unknown algorithm {name!r}{did_you_mean(name, algorithm_names())}; "
            f"accepted: {', '.join(algorithm_names())}"
        )
    return ALGORITHMS[name]


def load_algorithm_class(name: str) -> type:
    module_name, class_name = get_algorithm_entry(name).target.split(":")
    return getattr(importlib.import_module(module_name), class_name)
