"""Reward transfer: `irlbench transfer` trains SAC on a frozen learned reward in another task."""

import json

import pytest
import torch

from irlbench.cli import main
from irlbench.common.errors import UserError
from irlbench.core.resolve import resolve_config
from irlbench.run.build import build_algorithm, load_learned_reward
from irlbench.run.trainer import run_experiment

TINY_SAC = {"learning_starts": 50, "batch_size": 16, "hidden_sizes": [16, 16]}
TINY_RUN = {"eval_every": 100, "eval_episodes": 1}


@pytest.fixture
def gail_run(results):
    over = {"sac": TINY_SAC, "run": TINY_RUN, "disc_every": 50, "disc_steps": 1, "disc_batch_size": 16}
    folder, _ = run_experiment("gail", "Pendulum-v1", 0, over, 200, "src", results, progress=False)
    return folder


def test_transfer_command_on_the_cheap_pair(gail_run, results, capsys):
    rc = main(["transfer", "--from", str(gail_run), "--env", "PendulumHeavy-v1", "--steps", "200", "--baseline",
               "--episodes", "1", "--results", str(results), "--no-progress",
               "--set", "sac.learning_starts=50", "--set", "sac.batch_size=16", "--set", "run.eval_every=100",
               "--set", "run.eval_episodes=1"])
    assert rc == 0
    out = results / "transfer" / "gail-Pendulum-v1-seed0" / "sac" / "PendulumHeavy-v1" / "seed0"
    summary = json.loads((out / "transfer.json").read_text())
    assert set(summary["policies"]) == {"transfer (learned reward)", "SAC on the true reward"}
    assert summary["source_algo"] == "gail" and summary["target_task"] == "PendulumHeavy-v1"
    assert (out / "trajectories.png").stat().st_size > 1000
    assert "transfer (learned reward)" in capsys.readouterr().out


def test_transferred_policy_trains_on_the_frozen_learned_reward(gail_run, tmp_path):
    cfg = resolve_config("sac", "PendulumHeavy-v1", 0, {"reward_from": str(gail_run), "sac": TINY_SAC})
    algo = build_algorithm(cfg).algorithm
    algo.train_iteration(100)
    batch = algo.sac.buffer.sample(16, torch.Generator().manual_seed(0))
    source = load_learned_reward(gail_run, 3, 1)
    want = source.source.algorithm.reward(batch["obs"], batch["act"], batch["next_obs"])
    assert torch.allclose(algo.policy_reward(batch), want)
    assert not torch.allclose(algo.policy_reward(batch), batch["env_reward"])  # not the true reward


def test_a_terminating_row_of_a_frozen_iq_learn_reward_is_its_q_without_a_next_value(results):
    """IQ-Learn's recovered reward is Q - gamma V(s') on a move that continues and Q on one that ends the episode
    (its target's done mask): a SAC trained on it reads a terminating replay row so, not with V of the terminal
    state, which IQ-Learn never trains."""
    over = {"sac": TINY_SAC, "run": TINY_RUN}
    folder, _ = run_experiment("iq_learn", "InvertedPendulum-v4", 0, over, 200, "src", results, progress=False)
    learned = load_learned_reward(folder, 4, 1)
    iq = learned.source.algorithm
    obs, act = torch.randn(6, 4), torch.rand(6, 1) * 2 - 1
    batch = {"obs": obs, "act": act, "next_obs": obs + 0.5, "terminated": torch.tensor([0.0, 1, 0, 1, 1, 0])}
    torch.manual_seed(1)  # V(s') is a one-sample estimate (an action drawn from the policy): the same draw twice
    got = learned.batch_reward(batch)
    torch.manual_seed(1)
    continuing = learned.reward(obs, act, obs + 0.5)
    with torch.no_grad():
        q = torch.stack(list(iq.sac.critic(obs, act))).mean(0)
    ended = batch["terminated"] > 0.5
    torch.testing.assert_close(got[ended], q[ended])
    torch.testing.assert_close(got[~ended], continuing[~ended])
    assert not torch.allclose(got[ended], continuing[ended])


def test_transfer_refuses_bad_sources(gail_run, results):
    with pytest.raises(UserError, match="not a run folder"):
        load_learned_reward(results / "nowhere", 3, 1)
    with pytest.raises(UserError, match="obs 3, act 1.*obs 4, act 1"):
        load_learned_reward(gail_run, 4, 1)  # InvertedPendulum's spaces
    bc, _ = run_experiment("bc", "Pendulum-v1", 0, {"updates_per_iteration": 10, "run": {"eval_every": 10, "eval_episodes": 1}},
                           10, "src", results, progress=False)
    with pytest.raises(UserError, match="learns no reward"):
        load_learned_reward(bc, 3, 1)


def tensor_leaves(tree, prefix="") -> dict:
    if isinstance(tree, torch.Tensor):
        return {prefix: tree}
    if isinstance(tree, dict):
        return {k: v for key, sub in tree.items() for k, v in tensor_leaves(sub, f"{prefix}/{key}").items()}
    if isinstance(tree, (list, tuple)):
        return {k: v for i, sub in enumerate(tree) for k, v in tensor_leaves(sub, f"{prefix}/{i}").items()}
    return {}


def test_keep_best_keeps_the_best_evaluations_state_and_transfer_uses_it(results):
    import csv

    over = {"sac": TINY_SAC, "run": {**TINY_RUN, "keep_best": True}, "disc_every": 50, "disc_steps": 1,
            "disc_batch_size": 16}
    folder, rows = run_experiment("gail", "Pendulum-v1", 0, over, 400, "src-best", results, progress=False)
    best = torch.load(folder / "best.pt", weights_only=True)
    returns = [float(r["return_mean"]) for r in csv.DictReader(open(folder / "evals.csv"))]
    assert best["counters"]["rows"] == 1 + returns.index(max(returns))  # saved right after the best row
    reward = load_learned_reward(folder, 3, 1, best=True)
    rebuilt = tensor_leaves(reward.source.algorithm.state_dict())
    assert len(rebuilt) > 4 and rebuilt.keys() == tensor_leaves(best["algorithm"]).keys()
    assert all(torch.equal(rebuilt[k], v) for k, v in tensor_leaves(best["algorithm"]).items())  # best.pt's state
    rc = main(["transfer", "--from", str(folder), "--checkpoint", "best", "--env", "PendulumHeavy-v1", "--steps", "100",
               "--episodes", "1", "--results", str(results), "--no-progress", "--set", "sac.learning_starts=50",
               "--set", "sac.batch_size=16", "--set", "run.eval_every=100", "--set", "run.eval_episodes=1"])
    assert rc == 0
    out = results / "transfer" / "gail-Pendulum-v1-seed0" / "sac" / "PendulumHeavy-v1" / "seed0"
    assert json.loads((out / "transfer.json").read_text())["source_checkpoint"] == "best"


def test_transfer_from_best_needs_a_keep_best_run(gail_run):
    with pytest.raises(UserError, match="no best.pt.*run.keep_best=true"):
        load_learned_reward(gail_run, 3, 1, best=True)
