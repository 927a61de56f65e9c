"""Expert demonstrations in memory: `ExpertDemos`, which episodes a task hands a run, and the return the
run is normalised by."""

from __future__ import annotations

import dataclasses
import json
import sys
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from irlbench.common.errors import UserError
from irlbench.common.files import atomic_write
from irlbench.envs import SELECTION_KEYS, task_names

FORMAT_VERSION = 1


REQUIRED = ("observations", "actions", "rewards", "terminations", "truncations", "episode_lengths")


OPTIONAL_FOR_LFO = ("actions",)  # learning from observation reads no actions; such demos may lack them


ACTION_RECORDS = ("mean_actions", "sampled_actions", "raw_means")  # optional, one row per transition


DEMOS_FILE = "demos.npz"  # a task's committed demos: envs/experts/<task>/demos.npz


DEMO_ACTIONS = {"executed": "actions", "mean": "mean_actions", "sampled": "sampled_actions"}  # run.demo_actions


@dataclass
class ExpertDemos:
    observations: np.ndarray
    actions: np.ndarray | None  # None: observation-only demos (learning from observation)
    rewards: np.ndarray
    terminations: np.ndarray
    truncations: np.ndarray
    episode_lengths: np.ndarray
    qpos: np.ndarray | None = None
    qvel: np.ndarray | None = None
    meta: dict = field(default_factory=dict)
    mean_actions: np.ndarray | None = None
    sampled_actions: np.ndarray | None = None
    raw_means: np.ndarray | None = None

    # -- views ---------------------------------------------------------------------------
    @property
    def n_episodes(self) -> int:
        """Number of recorded episodes."""
        return len(self.episode_lengths)

    @property
    def n_transitions(self) -> int:
        """Number of transitions over all episodes."""
        return int(self.episode_lengths.sum())

    def _obs_index(self) -> tuple[np.ndarray, np.ndarray]:
        """Indices into `observations` of each transition's obs and next_obs."""
        starts = np.concatenate([[0], np.cumsum(self.episode_lengths + 1)[:-1]])
        obs_idx = np.concatenate([s + np.arange(n) for s, n in zip(starts, self.episode_lengths)])
        return obs_idx, obs_idx + 1

    def transitions(self) -> dict[str, np.ndarray]:
        """Flat (s, a, r, s', terminated, truncated) arrays, one row per transition."""
        i, j = self._obs_index()
        out = {"obs": self.observations[i], "act": self.actions, "rew": self.rewards,
               "next_obs": self.observations[j], "terminated": self.terminations,
               "truncated": self.truncations}
        if self.actions is None:
            del out["act"]  # observation-only: any reader of "act" fails loudly
        return out

    def next_actions(self) -> tuple[np.ndarray, np.ndarray]:
        """Each transition's next action (a_{t+1} of the same episode) and whether it has one: SARSA targets.

        An episode's last transition has none (zeros): after a termination the target needs none,
        after a truncation the caller must leave the row out or bootstrap another way."""
        if self.actions is None:
            raise UserError("next actions need demos with actions (these are observation-only)")
        nxt = np.zeros_like(self.actions)
        nxt[:-1] = self.actions[1:]
        has_next = np.ones(len(self.actions), dtype=bool)
        has_next[np.cumsum(self.episode_lengths) - 1] = False  # episode ends: a_{t+1} belongs to the next one
        nxt[~has_next] = 0.0
        return nxt, has_next

    def without_actions(self) -> ExpertDemos:
        """The same demos with the actions removed (learning from observation never sees them)."""
        return dataclasses.replace(self, actions=None, mean_actions=None, sampled_actions=None, raw_means=None)

    def with_actions(self, kind: str, source: str = "demos") -> ExpertDemos:
        """The demos with `actions` replaced by the expert's mean or sampled actions at the same states
        (run.demo_actions); "executed" keeps them. Raw means stay only where they belong to the actions now held."""
        if kind not in DEMO_ACTIONS:
            raise UserError(f"run.demo_actions must be one of {', '.join(DEMO_ACTIONS)}, got {kind!r}")
        if kind == "executed":
            return self
        chosen = getattr(self, DEMO_ACTIONS[kind])
        if chosen is None:
            raise UserError(f"{source}: run.demo_actions={kind} needs demos that store the expert's {kind} actions "
                            f"(irlbench expert writes them; these hold only the executed ones)")
        meta = {**self.meta, "executed_actions_replaced_by": kind}
        keep_raw = kind == "mean"  # a sampled action's raw value is not the raw mean
        return dataclasses.replace(self, actions=chosen, meta=meta, raw_means=self.raw_means if keep_raw else None)

    def raw_actions(self) -> np.ndarray | None:
        """The tanh preimage of each row's action, where the demos hold it exactly (mean actions of a squashed
        policy): lets a squashed learner's log pi of an expert action skip inverting tanh at the bound."""
        executed_is_mean = self.meta.get("executed_actions", "mean") == "mean" or \
            self.meta.get("executed_actions_replaced_by") == "mean"
        if self.raw_means is None or self.meta.get("raw_means") != "tanh_preimage" or not executed_is_mean:
            return None
        return self.raw_means

    def episode_returns(self) -> np.ndarray:
        """The true return of each episode."""
        ends = np.cumsum(self.episode_lengths)
        return np.add.reduceat(self.rewards, np.concatenate([[0], ends[:-1]])) if len(ends) else np.zeros(0)

    def subset(self, n: int) -> ExpertDemos:
        """The first n episodes (as the reference code takes them)."""
        if n > self.n_episodes:
            chosen = (f" that pass the task's demo_selection {self.meta['selection']} (of "
                      f"{self.meta.get('episodes_in_file')} recorded)") if self.meta.get("selection") else ""
            raise UserError(f"asked for {n} expert trajectories but the demos hold only {self.n_episodes}{chosen}")
        return self.episodes(np.arange(n))

    def episodes(self, which: np.ndarray) -> ExpertDemos:
        """The episodes at these indices, in that order."""
        which = np.asarray(which, dtype=np.int64)
        obs_starts = np.concatenate([[0], np.cumsum(self.episode_lengths + 1)[:-1]])
        act_starts = np.concatenate([[0], np.cumsum(self.episode_lengths)[:-1]])
        obs_rows = np.concatenate([np.arange(obs_starts[i], obs_starts[i] + self.episode_lengths[i] + 1) for i in which])
        act_rows = np.concatenate([np.arange(act_starts[i], act_starts[i] + self.episode_lengths[i]) for i in which])

        def take(arr, rows):
            return None if arr is None else arr[rows]

        return ExpertDemos(self.observations[obs_rows], take(self.actions, act_rows), self.rewards[act_rows],
                           self.terminations[act_rows], self.truncations[act_rows], self.episode_lengths[which],
                           take(self.qpos, obs_rows), take(self.qvel, obs_rows), dict(self.meta),
                           **{k: take(getattr(self, k), act_rows) for k in ACTION_RECORDS})

    # -- validation ----------------------------------------------------------------------
    def validate(self, source: str = "demos") -> None:
        """Shapes, dtypes and finiteness; raises a one-line UserError on the first problem."""
        lengths = self.episode_lengths
        if lengths.ndim != 1 or lengths.size == 0 or not np.issubdtype(lengths.dtype, np.integer) or (lengths <= 0).any():
            raise UserError(f"{source}: episode_lengths must be a non-empty 1-D array of positive integers")
        t, n = int(lengths.sum()), len(lengths)
        for name, arr, rows, ndim in [("observations", self.observations, t + n, 2), ("actions", self.actions, t, 2),
                                      ("rewards", self.rewards, t, 1), ("terminations", self.terminations, t, 1),
                                      ("truncations", self.truncations, t, 1)]:
            if arr is None:  # observation-only demos
                continue
            if arr.ndim != ndim or arr.shape[0] != rows:
                raise UserError(f"{source}: {name} has shape {arr.shape}, expected ({rows}{', d' if ndim == 2 else ''}) "
                                f"for {n} episodes of {t} steps")
        for name in ACTION_RECORDS:
            arr = getattr(self, name)
            if arr is not None and (arr.ndim != 2 or arr.shape[0] != t or
                                    (self.actions is not None and arr.shape[1] != self.actions.shape[1])):
                raise UserError(f"{source}: {name} has shape {arr.shape}, expected one row of the action's width "
                                f"per transition ({t})")
        for name in ("observations", "actions", "rewards", *ACTION_RECORDS):
            arr = getattr(self, name)
            if arr is None:
                continue
            if not np.issubdtype(arr.dtype, np.floating):
                raise UserError(f"{source}: {name} must be floating point, got dtype {arr.dtype}")
            if not np.isfinite(arr).all():
                raise UserError(f"{source}: {name} contains NaN or inf values")
        for name in ("terminations", "truncations"):
            if getattr(self, name).dtype != np.bool_:
                raise UserError(f"{source}: {name} must be boolean, got dtype {getattr(self, name).dtype}")
        ends = np.cumsum(lengths) - 1
        if self.terminations[np.setdiff1d(np.arange(t), ends)].any():
            raise UserError(f"{source}: a termination flag is set before the end of its episode")
        for name in ("qpos", "qvel"):
            arr = getattr(self, name)
            if arr is not None and (arr.ndim != 2 or arr.shape[0] != t + n or not np.isfinite(arr).all()):
                raise UserError(f"{source}: {name} must be finite with one row per observation ({t + n})")

    def check_task(self, task_name: str, obs_dim: int, act_dim: int, source: str = "demos",
                   env_id: str | None = None, env_kwargs: dict | None = None, n_actions: int | None = None) -> None:
        """The demos must come from this task (a Minari dataset: from its environment, version included) and
        fit its spaces (a Discrete task's, `n_actions`: one column of whole indices 0..n-1); engine mismatches
        are loud."""
        demo_task = self.meta.get("task")
        if demo_task is not None and demo_task != task_name:
            raise UserError(f"{source}: demos were recorded on task {demo_task!r}, not {task_name!r}")
        recorded_env = self.meta.get("minari_env_spec")
        if recorded_env and env_id and recorded_env != env_id:
            matching = [n for n in task_names() if n == recorded_env]
            hint = f"; run it on task {matching[0]}" if matching else ""
            family = recorded_env.rsplit("-v", 1)[0] == env_id.rsplit("-v", 1)[0]
            why = "physics and observations differ between versions" if family else "another environment"
            raise UserError(f"{source}: the dataset was recorded on {recorded_env}, task {task_name} runs {env_id}"
                            f" ({why}){hint}")
        recorded_kwargs = self.meta.get("minari_env_kwargs")
        if recorded_env and env_id and recorded_kwargs is not None and env_kwargs is not None:
            differ = sorted(k for k in {*recorded_kwargs, *env_kwargs} if recorded_kwargs.get(k) != env_kwargs.get(k))
            if differ:
                raise UserError(f"{source}: the dataset's {recorded_env} was made with "
                                f"{ {k: recorded_kwargs.get(k) for k in differ} }, task {task_name} with "
                                f"{ {k: env_kwargs.get(k) for k in differ} }: not the same environment")
        if self.observations.shape[1] != obs_dim:
            raise UserError(f"{source}: observations have dim {self.observations.shape[1]}, task {task_name} has {obs_dim}")
        if self.actions is not None and self.actions.shape[1] != act_dim:
            raise UserError(f"{source}: actions have dim {self.actions.shape[1]}, task {task_name} has {act_dim}")
        if n_actions is not None and self.actions is not None and len(self.actions):
            index = self.actions[:, 0]
            if not (np.array_equal(index, np.round(index)) and index.min() >= 0 and index.max() < n_actions):
                raise UserError(f"{source}: actions must be indices 0..{n_actions - 1} of task {task_name}'s "
                                f"{n_actions} discrete actions; found values {index.min():g}..{index.max():g}"
                                + ("" if np.array_equal(index, np.round(index)) else ", not all whole"))
        recorded = self.meta.get("versions", {}).get("mujoco")
        if recorded:
            import mujoco

            if recorded != mujoco.__version__:
                print(f"WARNING: {source} were recorded with mujoco {recorded} but mujoco {mujoco.__version__} is "
                      f"running: physics differ between versions, results are not comparable", file=sys.stderr)

    # -- storage -------------------------------------------------------------------------
    def save(self, path: Path) -> None:
        """Write the demos as a validated .npz (atomically). Mean actions identical to the executed ones (deterministic
        demos) are stored once (meta "mean_actions": "actions"); meta "storage" "replay" leaves the observations and
        states out, for `load_npz` to rebuild by replaying the actions (it keeps each episode's last observation as a
        check)."""
        arrays = {name: getattr(self, name) for name in REQUIRED if getattr(self, name) is not None}
        for name in ("qpos", "qvel", *ACTION_RECORDS):
            if getattr(self, name) is not None:
                arrays[name] = getattr(self, name)
        meta = dict(self.meta)
        if self.mean_actions is not None and self.actions is not None and np.array_equal(self.mean_actions, self.actions):
            del arrays["mean_actions"]
            meta["mean_actions"] = "actions"
        if meta.get("storage") == "replay":
            if "selected_episodes" in meta or meta.get("n_episodes") != self.n_episodes:
                raise UserError("replay storage needs every episode of a rollout, in order (their resets are seeded "
                                "by position); these demos are a selection")
            for name in ("observations", "qpos", "qvel"):
                arrays.pop(name, None)
            arrays["last_observations"] = self.observations[np.cumsum(self.episode_lengths + 1) - 1]
        arrays["meta_json"] = np.array(json.dumps({"format_version": FORMAT_VERSION, **meta}))

        def write(f):
            np.savez_compressed(f, **arrays)

        atomic_write(Path(path), write, binary=True)


def select_episodes(demos: ExpertDemos, rule: dict, source: str = "demos") -> ExpertDemos:
    """The episodes a task's `demo_selection` rule lets a run be handed, in file order: `full_length: true`
    keeps episodes that did not terminate (no fall), `min_return: X` those whose return is at least X (no
    stall). Every episode stays in the file; the kept indices and the rule go into the demos' metadata (and
    from there into the run's meta.json). An empty rule keeps all."""
    unknown = sorted(set(rule) - set(SELECTION_KEYS))
    if unknown:
        raise UserError(f"demo_selection: unknown key(s) {', '.join(unknown)}; accepted: {', '.join(SELECTION_KEYS)}")
    if not rule:
        return demos
    keep = np.ones(demos.n_episodes, dtype=bool)
    if rule.get("full_length"):
        ends = np.cumsum(demos.episode_lengths) - 1
        keep &= ~demos.terminations[ends]
    if rule.get("min_return") is not None:
        keep &= demos.episode_returns() >= float(rule["min_return"])
    kept = np.flatnonzero(keep)
    if len(kept) == 0:
        raise UserError(f"{source}: no episode passes the task's demo_selection {rule} (of {demos.n_episodes})")
    out = demos.episodes(kept)
    out.meta = {**demos.meta, "selection": dict(rule), "selected_episodes": kept.tolist(),
                "episodes_in_file": demos.n_episodes}
    if len(kept) < demos.n_episodes:  # the runs' normaliser: the expert level of the pool they are handed from
        out.meta[NORMALISER_KEY] = float(out.episode_returns().mean())
    return out


NORMALISER_KEY = "selected_return_mean"


def normaliser_return(meta: dict) -> float | None:
    """The expert return a run's scores are normalised by: the mean return of the episodes the task's
    demo_selection lets runs be handed (Hopper-v4: its 21 full-length demos, not all 25 with the 4 falls), or the
    whole file's expert return when the rule drops none. One normaliser per task, whatever n_expert_trajs is."""
    return meta.get(NORMALISER_KEY, meta.get("expert_return_mean"))
