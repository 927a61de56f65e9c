"""Episodes in the simulator: rolling out a policy into demos, and replaying replay-stored demos (reset
seeds and actions) back into observations, cached per file."""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np

from irlbench.common.errors import UserError
from irlbench.common.files import atomic_write, cache_dir
from irlbench.data.demos import ExpertDemos
from irlbench.envs import TaskSpec, get_task, make_env, sim_state
from irlbench.sac.discrete import action_dim


# -- demonstrations --------------------------------------------------------------------------
def rollout_demos(act, task: TaskSpec, n: int, seed: int, deterministic: bool) -> ExpertDemos:
    """n episodes of act(obs, deterministic), with MuJoCo states where the env has them. `act` returns the
    executed action, or (action, record) with the policy's mean, sampled and raw-mean actions at that state
    (policy_step_fn), which the demos then hold too."""
    env = make_env(task)
    env.reset(seed=0)  # some envs (Pendulum) have no state before their first reset
    has_state = sim_state(env) is not None
    obs_l, act_l, rew_l, term_l, trunc_l, lengths, qpos_l, qvel_l = [], [], [], [], [], [], [], []
    records: dict[str, list] = {}
    for i in range(n):
        obs, _ = env.reset(seed=seed * 100_000 + i)
        states, qp, qv = [obs], [], []
        if has_state:
            q, v = sim_state(env)
            qp.append(q)
            qv.append(v)
        done, steps = False, 0
        while not done:
            a = act(obs, deterministic)
            if isinstance(a, tuple):
                a, record = a
                for key, value in record.items():
                    records.setdefault(key, []).append(value)
            obs, r, terminated, truncated, _ = env.step(a)
            states.append(obs)
            act_l.append(a)
            rew_l.append(r)
            term_l.append(terminated)
            trunc_l.append(truncated)
            if has_state:
                q, v = sim_state(env)
                qp.append(q)
                qv.append(v)
            steps += 1
            done = terminated or truncated
        obs_l.extend(states)
        qpos_l.extend(qp)
        qvel_l.extend(qv)
        lengths.append(steps)
    actions = np.asarray(act_l, np.float32).reshape(len(act_l), -1)  # a Discrete task's indices: one column
    return ExpertDemos(np.asarray(obs_l, np.float32), actions, np.asarray(rew_l, np.float32),
                       np.asarray(term_l, bool), np.asarray(trunc_l, bool), np.asarray(lengths, np.int64),
                       np.asarray(qpos_l) if has_state else None, np.asarray(qvel_l) if has_state else None,
                       mean_actions=_record(records, "mean_actions"), sampled_actions=_record(records, "sampled_actions"),
                       raw_means=_record(records, "raw_means"))


def replay_demos(demos: ExpertDemos, last_observations: np.ndarray, source: str, cache_key: str | None = None) -> None:
    """Rebuild the observations and (float64) states of replay-stored demos in place: the rollout again (the same
    seeded resets) with the stored executed actions played back. MuJoCo is deterministic, so the replay must give
    every stored reward, flag and episode's last observation bit for bit; anything else (another engine build, an
    edited file) is refused, not repaired. A verified replay is kept in the cache under `cache_key` (the file's
    hash), so later loads of the same file skip it."""
    cached = _cached_replay(cache_key, demos, last_observations)
    if cached is not None:
        demos.observations, demos.qpos, demos.qvel = cached
        return
    m = demos.meta
    if demos.actions is None or m.get("task") is None or m.get("seed") is None:
        raise UserError(f"{source}: replay storage needs the executed actions and the rollout's task and seed")
    task = get_task(m["task"])
    if m.get("env_id") not in (None, task.env_id):
        raise UserError(f"{source}: recorded on {m['env_id']}, but task {task.name} now runs {task.env_id}: "
                        "the replay would be another environment's")
    _check_replay_actions(demos, task, source)
    played = iter(demos.actions)
    total = len(demos.actions)

    def play(obs, deterministic):
        action = next(played, None)
        if action is None:
            raise UserError(f"{source}: the replay ran past the {total} stored actions: {_diverged(m)}")
        return action

    start = time.perf_counter()
    again = rollout_demos(play, task, demos.n_episodes, int(m["seed"]), bool(m.get("deterministic", True)))
    ends = np.cumsum(again.episode_lengths + 1) - 1
    same = (np.array_equal(again.episode_lengths, demos.episode_lengths) and np.array_equal(again.rewards, demos.rewards)
            and np.array_equal(again.terminations, demos.terminations)
            and np.array_equal(again.truncations, demos.truncations)
            and np.array_equal(again.observations[ends], last_observations))
    if not same:
        raise UserError(f"{source}: replaying the stored actions does not reproduce the stored episodes: {_diverged(m)}")
    demos.observations, demos.qpos, demos.qvel = again.observations, again.qpos, again.qvel
    print(f"{source}: rebuilt {demos.n_episodes} episodes ({demos.n_transitions} steps) of {task.name} by replay in "
          f"{time.perf_counter() - start:.1f} s", file=sys.stderr)
    if cache_key is not None:
        arrays: dict[str, np.ndarray] = {k: v for k, v in (("observations", again.observations), ("qpos", again.qpos),
                                                           ("qvel", again.qvel)) if v is not None}
        try:
            atomic_write(_replay_cache_path(cache_key), lambda f: np.savez(f, **arrays), binary=True)  # type: ignore[arg-type]
        except UserError as exc:  # the cache only saves time: a load without it replays again
            print(f"{source}: replay not cached ({exc})", file=sys.stderr)


def _check_replay_actions(demos: ExpertDemos, task: TaskSpec, source: str) -> None:
    """The stored actions fit the task's action space and the episodes' lengths, so that a bad file is named
    here and not by the simulator halfway through the replay."""
    env = make_env(task)
    act_dim = action_dim(env.action_space)
    env.close()
    actions, expected = np.asarray(demos.actions), int(np.sum(demos.episode_lengths))
    if actions.ndim != 2 or actions.shape[1] != act_dim or len(actions) != expected:
        raise UserError(f"{source}: replay storage holds actions of shape {actions.shape}, but {task.name}'s episodes "
                        f"({demos.n_episodes}, {expected} steps) need ({expected}, {act_dim})")


def _replay_cache_path(cache_key: str) -> Path:
    import mujoco

    return cache_dir("replayed-demos", f"{cache_key}-mujoco{mujoco.__version__}.npz")


def _cached_replay(cache_key: str | None, demos: ExpertDemos, last_observations: np.ndarray):
    """(observations, qpos, qvel) of an earlier verified replay of this file, or None (none kept, or unreadable or
    not this file's: then the replay runs again and replaces it)."""
    if cache_key is None or not _replay_cache_path(cache_key).exists():
        return None
    try:
        with np.load(_replay_cache_path(cache_key), allow_pickle=False) as z:
            obs = z["observations"]
            qpos, qvel = (z[k] if k in z.files else None for k in ("qpos", "qvel"))
    except Exception:
        return None
    rows = demos.n_transitions + demos.n_episodes
    ends = np.cumsum(demos.episode_lengths + 1) - 1
    if not (all(a is None or a.shape[0] == rows for a in (obs, qpos, qvel)) and obs.shape[0] == rows
            and np.array_equal(obs[ends], last_observations)):
        return None
    return obs, qpos, qvel


def _record(records: dict[str, list], key: str) -> np.ndarray | None:
    """One action record of a rollout as an array (None where the policy gave none)."""
    return np.asarray(records[key], np.float32) if key in records else None


def _diverged(meta: dict) -> str:
    """Why a replay may differ, for its error."""
    import mujoco

    recorded = meta.get("versions", {}).get("mujoco")
    return (f"recorded with mujoco {recorded}, running {mujoco.__version__}; re-roll the demos on this machine with "
            f"`irlbench expert --env {meta.get('task')} --rollout-only --force`")
