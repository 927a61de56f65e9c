"""AIRL, DAC and GAIL on a terminating task (issues 20, 49): with absorbing states done as the DAC reference does,
both learn InvertedPendulum-v4 at the task's budget on 3 of 3 seeds and hold it to the end. The final
evaluation is checked, never the best one.

Measured here (irlbench run --algo A --env InvertedPendulum-v4 --seed k --steps 20000, 10 demos, final
return over 10 deterministic episodes; expert 1000): after the fixes AIRL 1000 / 1000 / 1000 and DAC
1000 / 1000 / 1000 at 20k. Before (code at 431f4b5): AIRL 3.0 / 3.0 / 4.0, DAC 1000 / 1000 / 1000 (DAC's
absorbing-state bug did not show on this task at this budget). Since airl.yaml's InvertedPendulum-v4 block
(SAC temperature 1, gradient penalty 4): AIRL 1.00 / 1.00 / 1.00 at 20k, at 1.00 from 14k / 12k / 10k on.

AIRL on Pendulum-v1 (airl.yaml's 1:1 schedule): learned at the task's 20k and held to 30k, every evaluation
from 20k on checked (10 episodes every 2000 steps), not the best. Measured at 9356948 (seeds 0-2): 0.95 / 0.93 /
0.93 at 20k, lowest from 20k to 30k 0.92 / 0.92 / 0.91 (to 40k: 0.86 / 0.81 / 0.91).
"""

import pytest

from irlbench.run.trainer import run_experiment


@pytest.mark.slow
@pytest.mark.parametrize("seed", [0, 1, 2])
@pytest.mark.parametrize("algo", ["airl", "dac"])
def test_learns_inverted_pendulum_and_holds_it(algo, seed, results):
    _, rows = run_experiment(algo, "InvertedPendulum-v4", seed, {}, 20000, "learn", results, progress=False)
    final = float(rows[-1]["normalised"])
    assert int(rows[-1]["env_steps"]) == 20000
    assert final >= 0.9, f"{algo} seed {seed}: final normalised {final:.3f} < 0.9 at 20000 env steps"


@pytest.mark.slow
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_airl_learns_pendulum_at_the_task_budget_and_holds_it(seed, results):
    overrides = {"run": {"eval_every": 2000, "eval_episodes": 10}}
    _, rows = run_experiment("airl", "Pendulum-v1", seed, overrides, 30000, "learn", results, progress=False)
    score = {int(r["env_steps"]): float(r["normalised"]) for r in rows}
    assert max(score) == 30000
    assert score[20000] >= 0.9, f"seed {seed}: normalised {score[20000]:.3f} < 0.9 at the task's 20000 env steps"
    after = {steps: s for steps, s in score.items() if steps > 20000}
    assert min(after.values()) >= 0.8, f"seed {seed}: falls after the budget: {after}"


@pytest.mark.slow
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_gail_learns_inverted_pendulum_at_the_budget_and_still_holds_it_at_twice_the_budget(seed, results):
    """Issue 49: GAIL with the reference's reward net (32x32 ReLU behind a RunningNorm, Adam lr 1e-3). Measured at
    the commit that made it (10 episodes every 2000 steps): 1.00 / 1.00 / 1.00 at 20k and at 40k on seeds 0/1/2
    (seeds 0 and 2 dip once, 0.29 and 0.36 at 26k); the 256x256 tanh net on raw inputs at lr 3e-4 it replaced ended
    at 0.08 / 0.16 / 0.13 at 20k."""
    _, rows = run_experiment("gail", "InvertedPendulum-v4", seed, {}, 40000, "learn", results, progress=False)
    score = {int(r["env_steps"]): float(r["normalised"]) for r in rows}
    assert max(score) == 40000
    assert score[20000] >= 0.9, f"seed {seed}: {score[20000]:.3f} < 0.9 at the task's 20000 env steps"
    assert score[40000] >= 0.9, f"seed {seed}: {score[40000]:.3f} < 0.9 at twice the budget"
