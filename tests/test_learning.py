"""BC from the committed demos reaches a stated fraction of the expert's score (Pendulum-v1: see the bc pins)."""

import pytest

from irlbench.run.build import build_algorithm
from irlbench.run.trainer import run_experiment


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


def test_bc_updates_lower_the_expert_negative_log_likelihood(tmp_path):
    # the training direction, in seconds: measured nll 0.80 -> 0.41 over 320 updates on the Pendulum demos
    # (with the likelihood's sign flipped: 25 -> 8e8)
    from irlbench.core.resolve import resolve_config

    learner = build_algorithm(resolve_config("bc", "Pendulum-v1", 0)).algorithm
    first = learner.train_iteration(20).metrics["nll"]
    for _ in range(3):
        last = learner.train_iteration(100).metrics["nll"]
    assert last < first - 0.2
