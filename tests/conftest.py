import os

os.environ.setdefault("OMP_NUM_THREADS", "1")

import numpy as np
import pytest
import torch

torch.set_num_threads(1)


@pytest.fixture
def interrupt(monkeypatch):
    """interrupt(algo, task, overrides, steps, suite, results, at): run seed 0 and stop it as Ctrl-C would, at its
    `at`-th trainer callback (the run folder then holds what a real interruption leaves)."""
    from irlbench.core import registry
    from irlbench.run.trainer import run_experiment

    def run(algo: str, task: str, over: dict, steps: int, suite: str, results, at: int) -> None:
        cls = registry.load_algorithm_class(algo)
        original, calls = cls.train_iteration, {"n": 0}

        def crashing(self, max_steps):
            calls["n"] += 1
            if calls["n"] == at:
                raise KeyboardInterrupt
            return original(self, max_steps)

        monkeypatch.setattr(cls, "train_iteration", crashing)
        with pytest.raises(KeyboardInterrupt):
            run_experiment(algo, task, 0, over, steps, suite, results, progress=False)
        monkeypatch.setattr(cls, "train_iteration", original)

    return run


@pytest.fixture
def results(tmp_path):
    """A fresh results root per test."""
    return tmp_path / "results"


def make_demos(n_eps=3, T=5, obs_dim=3, act_dim=1, task="Pendulum-v1", seed=0):
    from irlbench.data.demos import ExpertDemos

    rng = np.random.default_rng(seed)
    lengths = np.full(n_eps, T, dtype=np.int64)
    obs = rng.normal(size=(n_eps * (T + 1), obs_dim)).astype(np.float32)
    act = rng.uniform(-1, 1, size=(n_eps * T, act_dim)).astype(np.float32)
    rew = rng.normal(size=n_eps * T).astype(np.float32)
    term = np.zeros(n_eps * T, dtype=bool)
    trunc = np.zeros(n_eps * T, dtype=bool)
    trunc[T - 1::T] = True
    return ExpertDemos(obs, act, rew, term, trunc, lengths, meta={"task": task})


@pytest.fixture
def synthetic_demos():
    return make_demos()


def pytest_collection_modifyitems(config, items):
    """Pins first: they are the long tests (10-90 s each at their learning budgets); scheduled last, as file order
    put them, one xdist worker ran the final pins alone while the other sat idle."""
    pins_last = os.environ.get("IRLBENCH_PINS_LAST") == "1"  # tests/mutations.py: the fast tests answer first
    items.sort(key=lambda item: ("test_pinned_score_reproduces" in item.nodeid) != (not pins_last))


@pytest.fixture(scope="session", autouse=True)
def native_kernels_built():
    """Build (or load) the C++ SAC kernels before any test: on a fresh machine the first SAC user prints a one-time
    'building ...' line to stderr, which a test checking a one-line error would otherwise read as part of it."""
    from irlbench.sac import native

    native.kernels()
