"""A Hopper-v4 smoke of the published table1 `cpu` scale (issue 26): one method per family, each with exactly
the configuration the sweep runs (the suite's overrides: 1 demo, the paper's baseline settings), for a few
thousand steps instead of 200k. It checks that the published config builds, trains, evaluates and writes its
run files on the real task; learning is what the committed table shows, not this test."""

import math

import pytest

from irlbench.common.config import deep_merge
from irlbench.run.folder import read_status, run_dir
from irlbench.run.trainer import run_experiment
from irlbench.suite.specs import expand, load_suite

# one per family: behaviour cloning, adversarial, soft-Q imitation, sample-based IRL, moment matching, rank game
FAMILIES = {"bc": 1000, "gail": 3000, "iq_learn": 3000, "ml_irl": 3000, "mm": 3000, "rank_pal": 3000}


@pytest.mark.slow
@pytest.mark.parametrize("algo", sorted(FAMILIES))
def test_published_cpu_scale_config_runs_on_hopper(algo, results):
    suite = load_suite("table1", "cpu")
    spec = next(s for s in expand(suite) if s.algo == algo and s.task == "Hopper-v4" and s.seed == 0)
    steps = FAMILIES[algo]
    assert spec.steps is not None and spec.steps > steps  # the published budget, cut for the smoke
    overrides = deep_merge(spec.overrides, {"run": {"eval_every": steps, "eval_episodes": 2}})
    folder, rows = run_experiment(algo, "Hopper-v4", 0, overrides, steps, suite.name, results, progress=False)
    assert folder == run_dir(results, suite.name, algo, "Hopper-v4", 0)
    status = read_status(folder) or {}
    assert status.get("status") == "complete" and status.get("progress") == steps
    assert math.isfinite(float(rows[-1]["normalised"])) and int(rows[-1]["n_episodes"]) == 2
    assert all((folder / name).exists() for name in ("evals.csv", "metrics.jsonl", "config.yaml", "meta.json"))
