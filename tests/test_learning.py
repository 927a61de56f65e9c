"""BC from the committed demos reaches a stated fraction of the expert's score on cheap tasks."""

import pytest

from irlbench.trainer import run_experiment


@pytest.mark.parametrize("task,steps,floor", [
    # normalised score (0 = random policy, 1 = expert); measured 0.93-0.96 on Pendulum at 1000 updates
    ("Pendulum-v1", 2000, 0.8),
    # InvertedPendulum demos are 25 perfect 1000-step episodes; BC balances as well
    ("InvertedPendulum-v4", 2000, 0.9),
])
def test_bc_reaches_expert_fraction(task, steps, floor, results):
    _, rows = run_experiment("bc", task, 0, {"run": {"eval_every": steps, "eval_episodes": 5}}, steps,
                             "learn", results, progress=False)
    final = float(rows[-1]["normalised"])
    assert final >= floor, f"BC on {task}: normalised {final:.3f} < {floor}"
    assert float(rows[0]["normalised"]) < floor  # the untrained policy is not already there
