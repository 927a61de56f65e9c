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

import hashlib
import json
import os
import shutil
import tempfile
import warnings
import zipfile
import zlib
from pathlib import Path

import numpy as np

from irlbench.common.errors import UserError, one_line
from irlbench.data.demos import (
    DEMOS_FILE,
    NORMALISER_KEY,
    OPTIONAL_FOR_LFO,
    REQUIRED,
    ExpertDemos,
    normaliser_return,
    select_episodes,
)
from irlbench.data.rollout import replay_demos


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


def handed_demos_meta(task) -> dict | None:
    """The metadata of the demos a run of `task` is handed from (its committed demos after its demo_selection):
    what data.normaliser_return reads. None when the task has no committed demos."""
    meta = demo_meta(task)
    if meta is None or not task.demo_selection:
        return meta
    return select_episodes(load_demos(Path(task.expert_dir) / DEMOS_FILE), task.demo_selection).meta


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


def task_normaliser(task) -> float | None:
    """The expert return a task's runs are normalised by today: the mean return of the committed demos its
    demo_selection hands runs (NaN: demos without a recorded expert return; None: the task has no committed demos)."""
    meta = handed_demos_meta(task)
    return None if meta is None else (normaliser_return(meta) or float("nan"))
