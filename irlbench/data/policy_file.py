"""The exported expert policy's file format: `policy.pt` (plain weights, loaded with weights_only=True) and
`policy.json` (the architecture), and the step functions that act with a loaded policy.

Read by the expert pipeline (which writes them), DAgger (which queries the expert) and rank-game (which
rolls out noisy experts for its offline rankings); kept apart from the pipeline so those methods do not
import it.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import torch

from irlbench.common.errors import UserError, one_line
from irlbench.common.files import atomic_write, write_json
from irlbench.envs import get_task, make_env
from irlbench.envs.maze_walker import MazeWalkerExpert
from irlbench.sac.discrete import CategoricalPolicy
from irlbench.sac.networks import GaussianPolicy

POLICY_FILE, POLICY_META_FILE = "policy.pt", "policy.json"


def save_policy(policy, folder: Path) -> None:
    """A GaussianPolicy's or CategoricalPolicy's weights and architecture; a MazeWalkerExpert's walker, marked with
    its maze task."""
    folder.mkdir(parents=True, exist_ok=True)
    if isinstance(policy, MazeWalkerExpert):
        policy, arch = policy.walker, {**policy.walker.arch, "maze_walker_task": policy.task_name}
    else:
        arch = policy.arch
    atomic_write(folder / POLICY_FILE, lambda f: torch.save(policy.state_dict(), f), binary=True)
    write_json(folder / POLICY_META_FILE, arch)


def load_policy(folder: Path):
    """The expert policy kept in `folder`: a GaussianPolicy, a CategoricalPolicy (a Discrete task's expert; its
    architecture says kind: categorical), or for maze_walker experts the planner steering a GaussianPolicy
    (MazeWalkerExpert, called the same way)."""
    folder = Path(folder)
    if not (folder / POLICY_FILE).exists():
        raise UserError(f"no expert policy in {folder}; train one with `irlbench expert --env <task>`")
    try:
        arch = json.loads((folder / POLICY_META_FILE).read_text())
        maze_task = arch.pop("maze_walker_task", None)
        kind = arch.pop("kind", "gaussian")
        network = {"gaussian": GaussianPolicy, "categorical": CategoricalPolicy}[kind]
        policy = network(**{**arch, "hidden_sizes": tuple(arch["hidden_sizes"])})
    except Exception as exc:
        raise UserError(f"{folder / POLICY_META_FILE}: not an expert policy's architecture ({one_line(exc)[:120]})") from None
    try:  # weights_only: a file holding pickled objects is refused, never unpickled
        policy.load_state_dict(torch.load(folder / POLICY_FILE, weights_only=True))
    except Exception as exc:
        raise UserError(f"{folder / POLICY_FILE}: cannot load expert weights ({one_line(exc)[:120]})") from None
    if maze_task is not None:
        return maze_walker_policy(maze_task, policy.eval())
    return policy.eval()


def maze_walker_policy(task_name: str, walker: GaussianPolicy):
    """The maze planner steering `walker` through the maze of task `task_name`."""
    return MazeWalkerExpert(walker, make_env(get_task(task_name)).unwrapped.maze, task_name)


def policy_step_fn(policy, seed: int = 0):
    """step(obs, deterministic) -> (executed action, record) for a kept expert policy (see load_policy). The
    record holds, at that state, the policy's mean action, one sampled action (the executed one when not
    deterministic), and the raw mean: for a tanh-squashed policy its preimage u (normalised units, what an
    exact log pi needs), for an unsquashed one (PPO experts) the mean before clipping to the box (env units)."""
    if isinstance(policy, MazeWalkerExpert):
        walker_step = policy_step_fn(policy.walker, seed)
        return lambda obs, deterministic: walker_step(policy.walker_obs(obs), deterministic)
    generator = torch.Generator().manual_seed(seed)
    if isinstance(policy, CategoricalPolicy):
        return _categorical_step_fn(policy, generator)
    squash = policy.arch["squash"]

    def to_env(u: torch.Tensor) -> torch.Tensor:
        if squash:
            return torch.tanh(u) * policy._scale + policy._bias
        return torch.maximum(torch.minimum(u, policy.action_high), policy.action_low)

    @torch.inference_mode()
    def step(obs, deterministic: bool):
        mean, log_std = policy.distribution_params(torch.as_tensor(obs, dtype=torch.float32).unsqueeze(0))
        u_sampled = mean + log_std.exp() * torch.randn(mean.shape, generator=generator)
        record = {"mean_actions": to_env(mean)[0].numpy(), "sampled_actions": to_env(u_sampled)[0].numpy(),
                  "raw_means": mean[0].numpy()}
        return (record["mean_actions"] if deterministic else record["sampled_actions"]), record

    return step


def _categorical_step_fn(policy: CategoricalPolicy, generator: torch.Generator):
    """step(obs, deterministic) -> (action index, record) for a categorical expert: the record's mean action is the
    most probable one, its sampled action one drawn from pi (each a one-column index); there is no raw mean."""

    @torch.inference_mode()
    def step(obs, deterministic: bool):
        x = torch.as_tensor(obs, dtype=torch.float32).unsqueeze(0)
        best, drawn = policy.choose(x, True)[0], policy.choose(x, False, generator)[0]
        record = {"mean_actions": np.array([best], np.float32), "sampled_actions": np.array([drawn], np.float32)}
        return np.int64(best if deterministic else drawn), record

    return step


def policy_act_fn(policy, seed: int = 0):
    """act(obs, deterministic) -> action for a kept expert policy (see load_policy)."""
    step = policy_step_fn(policy, seed)
    return lambda obs, deterministic: step(obs, deterministic)[0]


def raw_mean_space(policy) -> str:
    """What a policy's `raw_means` record holds (said in the demos' metadata)."""
    if isinstance(policy, MazeWalkerExpert):
        policy = policy.walker
    if isinstance(policy, CategoricalPolicy):
        return "none"
    return "tanh_preimage" if policy.arch["squash"] else "unclipped_env_units"
