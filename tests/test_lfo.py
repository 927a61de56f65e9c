"""Learning from observation (`--set lfo=true`): demos without actions, methods that never read them."""

import numpy as np
import pytest
import torch

from irlbench.common.errors import UserError
from irlbench.core.registry import ALGORITHMS, lfo_names
from irlbench.core.resolve import resolve_config
from irlbench.data.files import load_demos
from irlbench.envs import get_task
from irlbench.run.build import build_algorithm
from irlbench.run.trainer import run_experiment

TINY_SAC = {"learning_starts": 50, "batch_size": 16, "hidden_sizes": [16, 16]}
TINY = {
    "irl": {"policy_steps": 100, "agent_trajs": 1},
    "adv": {"disc_every": 50, "disc_steps": 1, "disc_batch_size": 16, "disc_hidden_sizes": [16]},
}


@pytest.fixture
def obs_only_demos(tmp_path):
    """The committed Pendulum demos, saved again without their actions array."""
    demos = load_demos(get_task("Pendulum-v1").expert_dir / "demos.npz").without_actions()
    path = tmp_path / "obs_only.npz"
    demos.save(path)
    return path


def test_observation_only_demo_file_round_trips(obs_only_demos):
    import zipfile

    assert "actions.npy" not in zipfile.ZipFile(obs_only_demos).namelist()
    demos = load_demos(obs_only_demos)
    assert demos.actions is None and "act" not in demos.transitions()
    assert demos.subset(2).actions is None


def test_methods_that_need_actions_refuse_observation_only_demos(obs_only_demos, results):
    with pytest.raises(UserError, match="hold no actions.*lfo=true"):
        run_experiment("bc", "Pendulum-v1", 0, {"run": {"demos": str(obs_only_demos)}}, 100, "x", results,
                       progress=False)


@pytest.mark.parametrize("algo", sorted(ALGORITHMS))
def test_lfo_option_exactly_where_the_registry_says(algo):
    task = "GridWorld-v0" if ALGORITHMS[algo].tabular else "Pendulum-v1"
    if ALGORITHMS[algo].lfo:
        cfg = resolve_config(algo, task, 0, {"lfo": True})
        assert cfg.algorithm.lfo is True
    else:
        with pytest.raises(UserError, match="cannot learn from observation"):
            resolve_config(algo, task, 0, {"lfo": True})


def test_lfo_implies_a_state_only_reward():
    cfg = resolve_config("ml_irl", "Pendulum-v1", 0, {"lfo": True})
    assert cfg.algorithm.reward_input == "s"


@pytest.mark.parametrize("algo", lfo_names())
def test_lfo_runs_on_demos_without_actions(algo, obs_only_demos, results):
    family = "adv" if algo in ("gail", "dac") else "irl"
    over = {**TINY[family], "lfo": True, "sac": TINY_SAC, "run": {"eval_every": 100, "eval_episodes": 1,
                                                                  "demos": str(obs_only_demos)}}
    if algo == "f_irl":
        over["disc_steps"] = 5
    _, rows = run_experiment(algo, "Pendulum-v1", 0, over, 200, "lfo", results, progress=False)
    assert len(rows) >= 2 and np.isfinite(float(rows[-1]["return_mean"]))


def test_gail_lfo_discriminator_reads_state_pairs(obs_only_demos, tmp_path):
    cfg = resolve_config("gail", "Pendulum-v1", 0, {"lfo": True, "sac": TINY_SAC,
                                                    "run": {"demos": str(obs_only_demos)}})
    algo = build_algorithm(cfg).algorithm
    first = next(m for m in algo.disc if isinstance(m, torch.nn.Linear))
    assert first.in_features == 2 * 3  # (s, s') on Pendulum's 3-dim observations
    assert "act" not in algo.expert
