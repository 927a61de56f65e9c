"""Expert demonstrations: one in-memory form, one file format, one loader, one validator.

File format (`.npz`, arrays only, loaded with allow_pickle=False), laid out like a Minari
dataset with the episodes concatenated:
  observations   (sum(T_i + 1), obs_dim) float32   each episode's T_i + 1 observations
  actions        (sum(T_i), act_dim)     float32   (may be absent: observation-only demos, for LfO runs)
  rewards        (sum(T_i),)             float32   true environment reward
  terminations   (sum(T_i),)             bool
  truncations    (sum(T_i),)             bool
  episode_lengths (N,)                   int64
  qpos, qvel     (sum(T_i + 1), n)       float64   MuJoCo state at each observation (optional; float32 where
                 the task's expert.state_dtype says so, meta "state_dtype")
  mean_actions, sampled_actions (sum(T_i), act_dim) float32  the expert policy's mean action and one sample
                 at each state (optional; `actions` are the executed ones, meta "executed_actions" says which)
  raw_means      (sum(T_i), act_dim)     float32   the policy's mean before squashing (meta "raw_means":
                 tanh_preimage, normalised units) or before clipping (unclipped_env_units); optional
  meta_json      ()                      str       metadata (task, versions, seed, returns, ...)
Two storage savings, both said in the metadata: mean actions equal to the executed ones are stored once
("mean_actions": "actions"), and "storage": "replay" files (a task's expert.demo_storage) hold no observations
or states, only each episode's last observation (last_observations, (N, obs_dim) float32): the loader rebuilds
them by replaying the actions from the rollout's seeded resets and refuses the file unless the replay reproduces
every reward, flag and last observation bit for bit (a verified replay is cached, experts.replay_demos).
Minari datasets (the Farama standard) load through the same `load_demos`.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import os
import sys
import zipfile
import zlib
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from irlbench.errors import UserError, one_line

FORMAT_VERSION = 1
REQUIRED = ("observations", "actions", "rewards", "terminations", "truncations", "episode_lengths")
OPTIONAL_FOR_LFO = ("actions",)  # learning from observation reads no actions; such demos may lack them
ACTION_RECORDS = ("mean_actions", "sampled_actions", "raw_means")  # optional, one row per transition
DEMOS_FILE = "demos.npz"  # a task's committed demos: envs/experts/<task>/demos.npz


def demo_meta(task) -> dict | None:
    """The metadata of a task's committed demos, read without loading their arrays (None: none committed)."""
    path = Path(task.expert_dir) / DEMOS_FILE
    if not path.exists():
        return None
    try:
        with np.load(path, allow_pickle=False) as z:
            return json.loads(str(z["meta_json"]))
    except Exception as exc:
        raise UserError(f"{path}: unreadable demos ({one_line(exc)[:120]}); re-roll them with `irlbench expert "
                        f"--env {task.name} --rollout-only --force`") from None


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
                   env_id: str | None = None, env_kwargs: dict | None = None) -> None:
        """The demos must come from this task (a Minari dataset: from its environment, version included) and
        fit its spaces; engine mismatches are loud."""
        demo_task = self.meta.get("task")
        if demo_task is not None and demo_task != task_name:
            raise UserError(f"{source}: demos were recorded on task {demo_task!r}, not {task_name!r}")
        recorded_env = self.meta.get("minari_env_spec")
        if recorded_env and env_id and recorded_env != env_id:
            from irlbench.envs import task_names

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
        from irlbench.runs import atomic_write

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


SELECTION_KEYS = ("full_length", "min_return")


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


def handed_demos_meta(task) -> dict | None:
    """The metadata of the demos a run of `task` is handed from (its committed demos after its demo_selection):
    what data.normaliser_return reads. None when the task has no committed demos."""
    meta = demo_meta(task)
    if meta is None or not task.demo_selection:
        return meta
    return select_episodes(load_demos(Path(task.expert_dir) / DEMOS_FILE), task.demo_selection).meta


def normaliser_return(meta: dict) -> float | None:
    """The expert return a run's scores are normalised by: the mean return of the episodes the task's
    demo_selection lets runs be handed (Hopper-v4: its 21 full-length demos, not all 25 with the 4 falls), or the
    whole file's expert return when the rule drops none. One normaliser per task, whatever n_expert_trajs is."""
    return meta.get(NORMALISER_KEY, meta.get("expert_return_mean"))


MAX_MEMBER_BYTES = 4 * 2 ** 30  # one array of a demo file: far above any task's (Humanoid's 25 full demos ~40 MB)


def check_npz_members(path: Path) -> None:
    """Every member of the .npz read by its header before any is loaded: a plain .npy whose header's shape and
    dtype fit in the bytes the member holds. A header claiming (1e12, 3) would make numpy allocate terabytes; an
    object dtype would need a pickle; either is a one-line UserError naming the member."""
    with zipfile.ZipFile(path) as zf:
        for info in zf.infolist():
            name = info.filename.removesuffix(".npy")
            if info.file_size > MAX_MEMBER_BYTES:
                raise UserError(f"{path}: member {name} is {info.file_size:,} bytes, above the limit "
                                f"{MAX_MEMBER_BYTES:,} for one demo array")
            with zf.open(info) as fh:
                try:
                    version = np.lib.format.read_magic(fh)
                    read_header = (np.lib.format.read_array_header_1_0 if version == (1, 0)
                                   else np.lib.format.read_array_header_2_0)
                    shape, _, dtype = read_header(fh)
                except ValueError as exc:
                    raise UserError(f"{path}: member {name} is not a plain .npy array ({one_line(exc)[:100]})") from None
            if dtype.hasobject:
                raise UserError(f"{path}: member {name} holds pickled objects, which irlbench never loads; expected "
                                "plain arrays")
            claimed = int(np.prod(shape, dtype=np.float64)) * dtype.itemsize
            if claimed > info.file_size:
                raise UserError(f"{path}: member {name} claims shape {tuple(shape)} ({claimed:,} bytes) but holds "
                                f"{info.file_size:,} bytes (corrupt or forged)")


META_NUMBERS = ("expert_return_mean", "random_return_mean", "expert_return_std", NORMALISER_KEY)


def check_meta_types(meta: dict, path: Path) -> None:
    """The metadata fields runs compute with: numbers (or null) where numbers are expected."""
    for key in META_NUMBERS:
        value = meta.get(key)
        if value is not None and (isinstance(value, bool) or not isinstance(value, (int, float))):
            raise UserError(f"{path}: metadata {key} must be a number, got {type(value).__name__} {str(value)[:40]!r}")


def load_npz(path: Path) -> ExpertDemos:
    """Demos from an irlbench .npz, validated (a one-line error names what is wrong)."""
    path = Path(path)
    if not path.exists():
        raise UserError(f"demo file {path} does not exist; create it with `irlbench expert --env <task>` or point --set run.demos= at a file or minari:<dataset id>")
    if not path.is_file():
        raise UserError(f"demo source {path} is a directory, not a file; point --set run.demos= at its demos.npz")
    with open(path, "rb") as fh:
        magic = fh.read(4)
    if magic[:1] == b"\x80":
        raise UserError(f"{path}: holds a pickle, which irlbench never loads; expected an .npz of plain arrays")
    if magic[:2] != b"PK":
        raise UserError(f"{path}: not an .npz file (corrupt or truncated demo file, or another format)")
    try:
        check_npz_members(path)
        with np.load(path, allow_pickle=False) as z:
            arrays = {k: z[k] for k in z.files}
    except UserError:
        raise
    except ValueError as exc:
        if "pickle" in str(exc).lower():
            raise UserError(f"{path}: holds pickled objects, which irlbench never loads; expected plain arrays") from None
        raise UserError(f"{path}: corrupt or truncated demo file ({one_line(exc)[:120]})") from None
    except (zipfile.BadZipFile, zlib.error, OSError, EOFError, KeyError) as exc:
        raise UserError(f"{path}: corrupt or truncated demo file ({type(exc).__name__}: {one_line(exc)[:120]})") from None
    meta = {}
    if "meta_json" in arrays:
        try:
            meta = json.loads(str(arrays.pop("meta_json")))
        except json.JSONDecodeError:
            raise UserError(f"{path}: metadata is not valid JSON") from None
        except RecursionError:
            raise UserError(f"{path}: metadata (meta_json) nests too deep to read") from None
        if not isinstance(meta, dict):
            raise UserError(f"{path}: metadata (meta_json) must be a JSON object, got {type(meta).__name__}")
        check_meta_types(meta, path)
    replayed = meta.get("storage") == "replay"
    absent_by_design = {"observations"} if replayed else set()
    missing = [k for k in REQUIRED if k not in arrays and k not in OPTIONAL_FOR_LFO and k not in absent_by_design]
    if replayed and "last_observations" not in arrays:
        missing.append("last_observations")
    if missing:
        raise UserError(f"{path}: not an irlbench demo file, missing arrays {', '.join(missing)}")
    if meta.pop("mean_actions", None) == "actions" and "actions" in arrays:
        arrays["mean_actions"] = arrays["actions"].copy()  # stored once: the executed actions were the means
    demos = ExpertDemos(**{k: arrays.get(k) for k in REQUIRED}, qpos=arrays.get("qpos"), qvel=arrays.get("qvel"),  # type: ignore[arg-type]
                        meta=meta, mean_actions=arrays.get("mean_actions"), sampled_actions=arrays.get("sampled_actions"),
                        raw_means=arrays.get("raw_means"))  # validate() below names a missing or ill-typed array
    if replayed:
        from irlbench.experts import replay_demos

        replay_demos(demos, arrays["last_observations"], str(path), hashlib.sha256(path.read_bytes()).hexdigest()[:24])
    demos.validate(str(path))
    return demos


def flatten_dict_observations(space, observations: dict) -> np.ndarray:
    """(T, sum d_k) rows of a dict of (T, ...) arrays, in the order gymnasium.spaces.flatten uses for `space`
    (its keys' order: sorted), so demos and make_env's FlattenObservation agree."""
    keys = list(space.spaces.keys())
    missing = [k for k in keys if k not in observations]
    if missing:
        raise UserError(f"dict observations lack the key(s) {', '.join(missing)} of their space")
    n = len(observations[keys[0]])
    return np.concatenate([np.asarray(observations[k], dtype=np.float32).reshape(n, -1) for k in keys], axis=1)


def load_minari(dataset_id: str) -> ExpertDemos:
    """A local Minari dataset (offline), e.g. `minari:D4RL/pen/human-v2`."""
    if not dataset_id.strip():
        raise UserError("minari: needs a dataset id, e.g. --set run.demos=minari:mujoco/hopper/expert-v0")
    try:
        import minari

        local = set(minari.list_local_datasets())
    except Exception as exc:
        raise UserError(f"cannot load Minari dataset {dataset_id!r}: Minari's local store is unreadable ({one_line(exc)})") from None
    if dataset_id not in local:
        where = os.environ.get("MINARI_DATASETS_PATH", "~/.minari/datasets")
        raise UserError(f"cannot load Minari dataset {dataset_id!r}: it is not in the local store ({where}); "
                        f"download it first (`minari download {dataset_id}`); local: {', '.join(sorted(local)) or 'none'}")
    try:
        dataset = minari.load_dataset(dataset_id)
    except Exception as exc:  # minari raises several types for a broken dataset
        raise UserError(f"cannot load Minari dataset {dataset_id!r}: {one_line(exc)}") from None
    obs, act, rew, term, trunc, lengths = [], [], [], [], [], []
    for ep in dataset.iterate_episodes():
        if isinstance(ep.observations, dict):  # the same flattening as make_env (AntMaze datasets)
            obs.append(flatten_dict_observations(dataset.observation_space, ep.observations))
        else:
            obs.append(np.asarray(ep.observations, dtype=np.float32))
        act.append(np.asarray(ep.actions, dtype=np.float32).reshape(len(ep.actions), -1))
        rew.append(np.asarray(ep.rewards, dtype=np.float32))
        term.append(np.asarray(ep.terminations, dtype=bool))
        trunc.append(np.asarray(ep.truncations, dtype=bool))
        lengths.append(len(ep.actions))
    spec, stored = dataset.spec, dataset.storage.metadata
    meta = {"task": None, "source": f"minari:{dataset_id}",
            "minari_env_spec": spec.env_spec.id if spec.env_spec else None,
            "minari_env_kwargs": {k: v for k, v in (spec.env_spec.kwargs if spec.env_spec else {}).items()
                                  if k != "render_mode"},
            # the dataset's reference scores (random, expert) normalise a run's return, as the task's demos' do
            "random_return_mean": _finite_or_none(stored.get("ref_min_score")),
            "expert_return_mean": _finite_or_none(stored.get("ref_max_score"))}
    demos = ExpertDemos(np.concatenate(obs), np.concatenate(act), np.concatenate(rew), np.concatenate(term),
                        np.concatenate(trunc), np.asarray(lengths, dtype=np.int64), meta=meta)
    demos.validate(f"minari:{dataset_id}")
    return demos


def _finite_or_none(value) -> float | None:
    try:
        value = float(value)
    except (TypeError, ValueError):
        return None
    return value if np.isfinite(value) else None


def minari_dataset_id(task_name: str) -> str:
    """The local Minari id `irlbench expert --minari` writes a task's demos under."""
    return f"irlbench/{task_name.lower()}/expert-v0"


def save_minari(demos: ExpertDemos, dataset_id: str, env) -> Path:
    """The demos as a local Minari dataset (Farama's offline-data standard), recorded with `env`'s spec and
    spaces (so a load on a task of another version is refused) and the demos' random and expert returns as
    the dataset's reference scores. Built in a scratch folder of the local store and moved into place, so a
    crash leaves the previous dataset or none, never half of one."""
    import shutil
    import tempfile
    import warnings

    import minari
    from minari.data_collector import EpisodeBuffer
    from minari.storage import get_dataset_path

    if demos.actions is None:
        raise UserError("Minari datasets need actions; these demos hold observations only")
    root = get_dataset_path()  # the local store (MINARI_DATASETS_PATH or ~/.minari/datasets)
    buffers, obs_start, act_start = [], 0, 0
    for length in demos.episode_lengths.tolist():
        acts = slice(act_start, act_start + length)
        buffers.append(EpisodeBuffer(observations=list(demos.observations[obs_start:obs_start + length + 1]),
                                     actions=list(demos.actions[acts]), rewards=list(demos.rewards[acts]),
                                     terminations=list(demos.terminations[acts]),
                                     truncations=list(demos.truncations[acts]), infos={}))
        obs_start, act_start = obs_start + length + 1, act_start + length
    meta = demos.meta
    scratch = Path(tempfile.mkdtemp(prefix=".irlbench-", dir=root))
    previous = os.environ.get("MINARI_DATASETS_PATH")
    try:
        os.environ["MINARI_DATASETS_PATH"] = str(scratch)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # Minari's notices about fields irlbench leaves unset (author, ...)
            minari.create_dataset_from_buffers(
                dataset_id, buffers, env=env, algorithm_name=f"irlbench expert ({meta.get('expert_training', {}).get('algo', 'unknown')})",
                observation_space=env.observation_space, action_space=env.action_space,
                ref_min_score=meta.get("random_return_mean"), ref_max_score=meta.get("expert_return_mean"),
                description=f"irlbench demos of {meta.get('task')}: {demos.n_episodes} episodes, "
                            f"{'deterministic' if meta.get('deterministic') else 'sampled'} expert actions, seed {meta.get('seed')}")
        target = root / dataset_id
        target.parent.mkdir(parents=True, exist_ok=True)
        old = None
        if target.exists():
            old = target.with_name(f".{target.name}.old")
            shutil.rmtree(old, ignore_errors=True)
            os.replace(target, old)
        os.replace(scratch / dataset_id, target)
        if old is not None:
            shutil.rmtree(old, ignore_errors=True)
        return target
    except UserError:
        raise
    except Exception as exc:
        raise UserError(f"cannot write Minari dataset {dataset_id!r}: {one_line(exc)}") from None
    finally:
        if previous is None:
            os.environ.pop("MINARI_DATASETS_PATH", None)
        else:
            os.environ["MINARI_DATASETS_PATH"] = previous
        shutil.rmtree(scratch, ignore_errors=True)


def load_demos(source: str | Path) -> ExpertDemos:
    """The one loader: `minari:<dataset id>` or a path to an irlbench `.npz` file."""
    text = str(source)
    if text.startswith("minari:"):
        return load_minari(text[len("minari:"):])
    return load_npz(Path(text))
