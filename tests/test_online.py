"""The online-SAC base (irlbench/core/online.py): the shared loop a method reduces to its own maths in."""

import io
from dataclasses import replace

import numpy as np
import torch

from irlbench.core.algorithm import Context
from irlbench.core.online import OnlineSAC
from irlbench.core.resolve import resolve_config
from irlbench.envs import make_env


class Probe(OnlineSAC):
    """A method whose reward is a constant and that counts its own updates (checkpointed)."""

    name = "probe"
    Config = dict
    has_policy_reward = True
    checkpointed = ("own_updates",)

    def __init__(self, cfg, ctx):
        super().__init__(cfg, ctx)
        self.own_updates = 0

    def policy_reward(self, batch):
        return torch.full((batch["obs"].shape[0],), 7.0)

    def update(self):
        self.own_updates += 1
        return super().update()

    def iteration_metrics(self):
        return {"own_updates": float(self.own_updates)}


def probe(chunk: int = 40, learning_starts: int = 10) -> Probe:
    cfg = resolve_config("sac", "Pendulum-v1", 0, {"sac": {"learning_starts": learning_starts, "batch_size": 8,
                                                            "hidden_sizes": [16, 16]}})
    run = replace(cfg.run, chunk=chunk)
    ctx = Context(task=cfg.task, demos=None, sac=cfg.sac, run=run, seed=0, env=make_env(cfg.task),
                  eval_env=make_env(cfg.task))
    torch.manual_seed(0)
    return Probe({}, ctx)


def test_an_iteration_is_one_chunk_of_env_steps_or_what_the_budget_has_left():
    algo = probe(chunk=40, learning_starts=10)
    info = algo.train_iteration(max_steps=1000)
    assert (info.steps, info.env_steps) == (40, 40)
    assert info.updates == algo.own_updates == 31        # one update per env step from the learning_starts-th on
    assert info.metrics["own_updates"] == 31.0           # the subclass's iteration_metrics join the row
    short = algo.train_iteration(max_steps=15)
    assert (short.steps, short.env_steps, short.updates) == (15, 15, 15)


def test_sac_batches_are_relabelled_with_the_policy_reward_and_only_when_the_method_has_one():
    algo = probe()
    seen = []
    algo.sac.train_step = lambda reward_fn: seen.append(reward_fn) or {}
    algo.update()
    batch = {"obs": torch.zeros(3, 3)}
    assert seen[0](batch).tolist() == [7.0, 7.0, 7.0]
    algo.has_policy_reward = False
    algo.update()
    assert seen[1] is None                               # the env's reward


def test_a_checkpoint_restores_the_agent_the_stepper_and_the_subclass_names():
    algo = probe(chunk=60)
    algo.train_iteration(60)
    state, rng = algo.state_dict(), torch.get_rng_state()  # the trainer checkpoints torch's global RNG beside it
    assert {"sac", "stepper", "own_updates"} <= set(state)
    saved = io.BytesIO()
    torch.save(state, saved)                             # through bytes, as a checkpoint file: nothing shared
    saved.seek(0)
    fresh = probe(chunk=60)
    fresh.load_state_dict(torch.load(saved, weights_only=False))
    assert fresh.own_updates == algo.own_updates == 51
    obs = np.zeros((2, 3), dtype=np.float32)
    np.testing.assert_array_equal(fresh.act(obs, True), algo.act(obs, True))
    # both continue identically: the stepper's env, RNG and the agent's buffer came back with it
    torch.set_rng_state(rng)
    a = algo.train_iteration(20)
    torch.set_rng_state(rng)
    b = fresh.train_iteration(20)
    assert a.metrics == b.metrics
    np.testing.assert_array_equal(fresh.act(obs, True), algo.act(obs, True))
