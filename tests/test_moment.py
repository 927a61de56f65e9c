"""MM / FILTER / HyPE: the moment loss, OAdam and the hybrid schedule by hand, resets to expert states, smoke runs."""


import numpy as np
import pytest
import torch

from irlbench.algorithms.moment.core import OAdam, hybrid_ratio, moment_loss
from irlbench.core.resolve import resolve_config
from irlbench.run.build import build_algorithm
from irlbench.run.trainer import run_experiment

FAST = {"policy_steps": 100, "agent_trajs": 1, "f_batch_size": 64,
        "sac": {"learning_starts": 50, "batch_size": 16, "hidden_sizes": [16, 16]},
        "run": {"eval_every": 100, "eval_episodes": 1}}


def test_moment_loss_and_hybrid_schedule():
    assert moment_loss(torch.tensor([1.0, 3.0]), torch.tensor([5.0])).item() == pytest.approx(2.0 - 5.0)
    schedule = ((0.2, 0.1, 100), (0.1, 0.01, 1000))
    assert hybrid_ratio(schedule, 0) == pytest.approx(0.2)
    assert hybrid_ratio(schedule, 50) == pytest.approx(0.15)
    assert hybrid_ratio(schedule, 550) == pytest.approx(0.1 + (0.01 - 0.1) * 450 / 900)
    assert hybrid_ratio(schedule, 5000) == pytest.approx(0.01)


def test_oadam_first_steps_by_hand():
    p = torch.nn.Parameter(torch.tensor([1.0]))
    opt = OAdam([p], lr=0.1)
    for g in (2.0, -1.0):
        p.grad = torch.tensor([g])
        opt.step()
    # step 1: u1 = m1_hat / sqrt(v1_hat) = 1 (sign of g); p = 1 - 0.1 * 2 * 1
    # step 2: m2 = 0.9*0.2 - 0.1 = 0.08, v2 = 0.999*0.004 + 0.001 = 0.004996
    m2_hat, v2_hat = 0.08 / (1 - 0.81), 0.004996 / (1 - 0.998001)
    u2 = m2_hat / (np.sqrt(v2_hat) + 1e-8)
    assert p.item() == pytest.approx(1 - 0.2 - 0.1 * (2 * u2 - 1.0), rel=1e-5)


def test_filter_resets_to_expert_states(tmp_path):
    cfg = resolve_config("filter", "InvertedPendulum-v4", 0, {**FAST, "reset_prob": 1.0})
    algo = build_algorithm(cfg).algorithm
    obs, _ = algo.ctx.env.reset(seed=3)
    demos = algo.ctx.demos
    assert any(np.allclose(obs, o, atol=1e-6) for o in demos.observations)  # an expert state


def test_filter_without_simulator_states_is_refused(tmp_path):
    from irlbench.common.errors import UserError
    from tests.conftest import make_demos

    path = tmp_path / "no_state.npz"
    make_demos().save(path)
    cfg = resolve_config("filter", "Pendulum-v1", 0, {**FAST, "run": {"demos": str(path), "eval_every": 100,
                                                                       "eval_episodes": 1, "n_expert_trajs": 3}})
    with pytest.raises(UserError, match="hold no simulator states"):
        build_algorithm(cfg)


def test_hype_mixes_expert_transitions(tmp_path):
    cfg = resolve_config("hype", "Pendulum-v1", 0, {**FAST, "hybrid_schedule": [[0.5, 0.5, 10]]})
    algo = build_algorithm(cfg).algorithm
    algo.stepper.step(60, update=lambda: {})
    seen = {}
    original = algo.sac.update

    def spy(batch, reward_fn=None):
        seen["obs"] = batch["obs"]
        return original(batch, reward_fn)

    algo.sac.update = spy
    algo.update()
    expert_obs = algo.hybrid_expert["obs"]
    from_expert = [(expert_obs == row).all(1).any().item() for row in seen["obs"]]
    assert len(from_expert) == 16 and all(from_expert[8:])  # half of the minibatch, appended after the agent's


@pytest.mark.parametrize("algo,task", [("mm", "Pendulum-v1"), ("hype", "Pendulum-v1"), ("filter", "InvertedPendulum-v4")])
def test_smoke_runs(algo, task, results):
    _, rows = run_experiment(algo, task, 0, FAST, 200, "smoke", results, progress=False)
    assert len(rows) == 3
