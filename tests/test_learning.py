"""BC from the committed demos reaches a stated fraction of the expert's score (Pendulum-v1: see the bc pins)."""

import pytest

from irlbench.trainer import run_experiment


@pytest.mark.parametrize("seed", [0, 1])
@pytest.mark.parametrize("task,steps,floor", [
    # InvertedPendulum demos are 25 perfect 1000-step episodes; BC balances as well
    ("InvertedPendulum-v4", 2000, 0.9),
])
def test_bc_reaches_expert_fraction(task, steps, floor, seed, results):
    _, rows = run_experiment("bc", task, seed, {"run": {"eval_every": steps, "eval_episodes": 5}}, steps,
                             "learn", results, progress=False)
    final = float(rows[-1]["normalised"])
    assert final >= floor, f"BC on {task}: normalised {final:.3f} < {floor}"
    assert float(rows[0]["normalised"]) < floor  # the untrained policy is not already there
