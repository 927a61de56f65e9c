"""Determinism, resume after an interruption, and locking of run folders."""

import pytest

from irlbench.common.errors import UserError
from irlbench.common.files import locked
from irlbench.core.resolve import resolve_config
from irlbench.run.folder import read_rows
from irlbench.run.trainer import Trainer, run_experiment

FAST = {"updates_per_iteration": 50, "run": {"eval_every": 100, "eval_episodes": 2}}


def strip_wall(rows):
    return [{k: v for k, v in r.items() if k != "wall_s"} for r in rows]


def test_same_seed_twice_identical_rows(results):
    _, a = run_experiment("bc", "Pendulum-v1", 3, FAST, 300, "a", results, progress=False)
    _, b = run_experiment("bc", "Pendulum-v1", 3, FAST, 300, "b", results, progress=False)
    assert len(a) == 4 and strip_wall(a) == strip_wall(b)
    _, c = run_experiment("bc", "Pendulum-v1", 4, FAST, 300, "c", results, progress=False)
    assert strip_wall(a) != strip_wall(c)


def test_interrupted_run_resumes_to_the_same_rows(results, interrupt):
    _, reference = run_experiment("bc", "Pendulum-v1", 0, FAST, 400, "ref", results, progress=False)
    interrupt("bc", "Pendulum-v1", FAST, 400, "crash", results, at=5)  # after the checkpoint at 200 updates
    folder = results / "crash" / "bc" / "Pendulum-v1" / "seed0"
    assert len(read_rows(folder / "evals.csv")) == 3  # rows at 0, 100, 200 survive
    _, resumed = run_experiment("bc", "Pendulum-v1", 0, FAST, 400, "crash", results, progress=False)
    assert strip_wall(resumed) == strip_wall(reference)


def test_a_run_started_on_other_demos_is_not_resumed_on_todays(results, interrupt):
    """The task's expert replaced while a run stood half-way: going on would normalise its scores by two experts."""
    import json

    interrupt("bc", "Pendulum-v1", FAST, 400, "swap", results, at=3)
    meta_path = results / "swap" / "bc" / "Pendulum-v1" / "seed0" / "meta.json"
    meta = json.loads(meta_path.read_text())
    today = meta["demos"]["expert_return_mean"]
    meta["demos"]["expert_return_mean"] = today - 50.0  # as written by a run on the expert before today's
    meta_path.write_text(json.dumps(meta))
    with pytest.raises(UserError, match=r"started on other demos \(expert return .*\) than Pendulum-v1 has now "
                                        r"\(expert return -1?\d+\.\d+ \(sac"):
        run_experiment("bc", "Pendulum-v1", 0, FAST, 400, "swap", results, progress=False)
    meta["demos"]["expert_return_mean"] = today  # the demos it started on: it goes on
    meta_path.write_text(json.dumps(meta))
    _, rows = run_experiment("bc", "Pendulum-v1", 0, FAST, 400, "swap", results, progress=False)
    assert int(rows[-1]["updates"]) == 400


def test_complete_run_is_skipped_and_other_config_refused(results):
    folder, rows = run_experiment("bc", "Pendulum-v1", 0, FAST, 100, "s", results, progress=False)
    mtime = (folder / "evals.csv").stat().st_mtime_ns
    _, again = run_experiment("bc", "Pendulum-v1", 0, FAST, 100, "s", results, progress=False)
    assert again == rows and (folder / "evals.csv").stat().st_mtime_ns == mtime
    with pytest.raises(UserError, match="different config"):
        run_experiment("bc", "Pendulum-v1", 0, {**FAST, "lr": 0.1}, 100, "s", results, progress=False)


def test_locked_folder_refuses_a_second_runner(results):
    cfg = resolve_config("bc", "Pendulum-v1", 0, FAST, 100)
    folder = results / "lock"
    with locked(folder):
        with pytest.raises(UserError, match="in use by another process"):
            Trainer(cfg, folder, progress=False).run()


def test_lockstep_evaluation_runs_the_same_episodes_as_one_at_a_time():
    """evaluate(envs=...) steps the episodes side by side with one batched act per step: same seeds, lengths and
    returns (to rounding: a batched matrix product is not bit-identical to one row's) and the same order."""
    for name in ("Pendulum-v1", "InvertedPendulum-v4"):
        _check_lockstep_evaluation(name)


def _check_lockstep_evaluation(name: str) -> None:
    import numpy as np

    from irlbench.data.evaluate import evaluate, lockstep_envs
    from irlbench.envs import get_task, make_env
    from irlbench.sac.agent import SAC, SACConfig

    task = get_task(name)
    env = make_env(task)
    agent = SAC(env.observation_space.shape[0], env.action_space.shape[0], env.action_space.low,
                env.action_space.high, SACConfig(hidden_sizes=(32, 32)), seed=1)
    calls: list[int] = []

    def act(obs, det):
        calls.append(1 if obs.ndim == 1 else len(obs))
        return agent.act(obs, det)

    alone = evaluate(act, env, 4)
    n_alone = len(calls)
    envs = lockstep_envs(env, lambda: make_env(task), 4, batch_act=True)
    assert envs is not None and len(envs) == 4 and envs[0] is env
    together = evaluate(act, env, 4, envs=envs)
    assert (together.lengths == alone.lengths).all()
    np.testing.assert_allclose(together.returns, alone.returns, rtol=1e-5, atol=1e-4)
    assert len(calls) - n_alone == together.lengths.max() < n_alone  # one call per step for all episodes
    # three envs for four episodes: two rounds, the same episodes in the same order
    np.testing.assert_allclose(evaluate(act, env, 4, envs=envs[:3]).returns, alone.returns, rtol=1e-5, atol=1e-4)
    assert lockstep_envs(env, lambda: make_env(task), 4, batch_act=False) is None  # tabular policies: one at a time
    assert evaluate(act, env, 2, deterministic=False, envs=envs).deterministic is False  # sampled: one at a time
