"""Regression: re-run the pinned small-scale set and compare with results/pinned/scores.json.

The pins were written by `irlbench pin --update` at the commit recorded in the file. Tolerance:
pins.TOLERANCE on the normalised score (bit-identical on the same machine and software).
"""

import pytest

from irlbench import pins
from irlbench.registry import ALGORITHMS

PINNED = pins.load()


def test_every_registered_algorithm_is_pinned():
    assert {s["algo"] for s in PINNED["scores"]} == set(ALGORITHMS)
    assert PINNED["tolerance_normalised"] == pins.TOLERANCE


@pytest.mark.parametrize("pinned", PINNED["scores"], ids=[s["algo"] for s in PINNED["scores"]])
def test_pinned_score_reproduces(pinned, results):
    spec = {k: pinned[k] for k in ("algo", "task", "steps", "overrides")}
    assert spec in pins.pinned_runs(), "the pinned set changed: re-pin with `irlbench pin --update` and say why"
    got = pins.run_pinned(spec, results)
    assert abs(got["normalised"] - pinned["normalised"]) <= PINNED["tolerance_normalised"], (
        f"{spec['algo']} on {spec['task']}: normalised {got['normalised']:.4f}, pinned {pinned['normalised']:.4f} "
        f"at {pinned.get('commit', PINNED['commit'])}")
