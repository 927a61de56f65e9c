"""Config resolution: YAML default block + per-task block + --set overrides -> frozen dataclasses.

Every key must be a field of the target dataclass; unknown keys and ill-typed values are
UserErrors that name the key and what is accepted.
"""

from __future__ import annotations

import dataclasses
import math
import os
import re
import types
import typing
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import yaml

from irlbench.common.errors import UserError, did_you_mean

YAML_MAX_VALUES = 100_000  # values a config or suite expands to, aliases expanded: far above any real one
YAML_MAX_DEPTH = 50         # nesting levels (irlbench's deepest file has 4)
YAML_MAX_BYTES = 1_000_000  # a settings file, not a dataset


def decode_text(raw: bytes, path: Path) -> str:
    """A settings file's text: UTF-8 (a UTF-8 byte-order mark allowed), else a one-line UserError that says which
    encoding it looks like."""
    if raw.startswith((b"\xff\xfe", b"\xfe\xff")):
        raise UserError(f"{path} is UTF-16 encoded; save it as UTF-8")
    try:
        return raw.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise UserError(f"{path} is not UTF-8 text (byte {exc.start}); save it as UTF-8") from None


def check_expansion(data: Any, path: Path) -> None:
    """Refuse a document whose aliases expand it beyond YAML_MAX_VALUES values or YAML_MAX_DEPTH levels (a
    'billion laughs' file is 1 KB that names 1e9 values: whatever walks it later, an error message included,
    would hang). Counts as if every alias were copied, stopping at the limit."""
    count = 0
    stack: list[tuple[Any, int]] = [(data, 0)]
    while stack:
        node, depth = stack.pop()
        count += 1
        if count > YAML_MAX_VALUES:
            raise UserError(f"{path} expands to more than {YAML_MAX_VALUES:,} values (YAML anchors and aliases "
                            "repeated inside each other?); a settings file is far smaller")
        if depth > YAML_MAX_DEPTH:
            raise UserError(f"{path} nests deeper than {YAML_MAX_DEPTH} levels; a settings file is far flatter")
        if isinstance(node, dict):
            stack.extend((v, depth + 1) for kv in node.items() for v in kv)
        elif isinstance(node, list):
            stack.extend((v, depth + 1) for v in node)


def load_yaml(path: Path) -> dict:
    """Safe-load a YAML mapping from a UTF-8 file of bounded size, expansion and depth; anything else (syntax,
    encoding, an alias bomb, a document nested too deep for the parser) is a one-line UserError."""
    try:
        with open(path, "rb") as fh:
            raw = fh.read(YAML_MAX_BYTES + 1)
    except OSError as exc:
        raise UserError(f"cannot read config {path}: {exc.strerror}") from None
    if len(raw) > YAML_MAX_BYTES:
        raise UserError(f"{path} is over {YAML_MAX_BYTES:,} bytes; a settings file is far smaller")
    text = decode_text(raw, Path(path))
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" at line {mark.line + 1}" if mark is not None else ""
        raise UserError(f"YAML syntax error in {path}{where}: {getattr(exc, 'problem', exc)}") from None
    except RecursionError:
        raise UserError(f"{path} nests too deep to parse; a settings file is far flatter") from None
    check_expansion(data, Path(path))
    if data is None:
        return {}
    if not isinstance(data, dict):
        raise UserError(f"{path} must hold a mapping at top level, got {type(data).__name__}")
    return data


def parse_set_overrides(items: list[str]) -> dict[str, Any]:
    """Parse `key=value` strings; values are YAML scalars (never eval'd). Dotted keys nest."""
    out: dict[str, Any] = {}
    for item in items:
        key, sep, raw = item.partition("=")
        key = key.strip()
        if not sep or not key:
            raise UserError(f"malformed --set {item!r}: expected key=value, e.g. --set lr=3e-4")
        try:
            value = yaml.safe_load(raw) if raw.strip() else None
        except (yaml.YAMLError, RecursionError):
            raise UserError(f"malformed --set {item[:80]!r}: its value is not a YAML scalar") from None
        check_expansion(value, Path(f"--set {key}"))
        if isinstance(value, dict):
            if re.fullmatch(r"[^\s:{}]+:", raw.strip()):  # `run.demos=minari:` is a string ending in a colon
                value = raw.strip()
            else:
                raise UserError(f"malformed --set {item!r}: value must be a scalar or a list")
        value = _yaml11_number(value)
        node = out
        parts = key.split(".")
        for part in parts[:-1]:
            node = node.setdefault(part, {})
            if not isinstance(node, dict):
                raise UserError(f"--set {item!r} conflicts with an earlier --set of {part!r}")
        node[parts[-1]] = value
    return out


_FLOAT = re.compile(r"^[-+]?(\d+\.?\d*|\.\d+)([eE][-+]?\d+)$")


def _yaml11_number(value: Any) -> Any:
    """YAML 1.1 reads '3e-4' as a string; every user means the number."""
    if isinstance(value, str) and _FLOAT.match(value.strip()):
        return float(value)
    return value


def deep_merge(*layers: Mapping[str, Any]) -> dict[str, Any]:
    """Merge mappings left to right; nested mappings merge, everything else is replaced."""
    out: dict[str, Any] = {}
    for layer in layers:
        for key, value in (layer or {}).items():
            if isinstance(value, Mapping) and isinstance(out.get(key), dict):
                out[key] = deep_merge(out[key], value)
            else:
                out[key] = dict(value) if isinstance(value, Mapping) else value
    return out


def _coerce(value: Any, annotation: Any, where: str) -> Any:
    """Check/convert one value against a field annotation (int, float, bool, str, tuple, Optional)."""
    origin = typing.get_origin(annotation)
    args = typing.get_args(annotation)
    if origin in (typing.Union, types.UnionType):
        if value is None and type(None) in args:
            return None
        errors = []
        for arg in args:
            if arg is type(None):
                continue
            try:
                return _coerce(value, arg, where)
            except UserError as exc:
                errors.append(str(exc))
        raise UserError(errors[0] if errors else f"{where}: bad value {value!r}")
    if isinstance(annotation, type) and dataclasses.is_dataclass(annotation):
        if not isinstance(value, Mapping):
            raise UserError(f"{where} must be a mapping of {annotation.__name__} fields, got {value!r}")
        return build_dataclass(annotation, value, where)
    if origin is tuple:
        if not isinstance(value, (list, tuple)):
            raise UserError(f"{where} must be a list, got {value!r}")
        item_type = args[0] if args else Any
        return tuple(_coerce(v, item_type, f"{where}[{i}]") for i, v in enumerate(value))
    if origin is typing.Literal:
        if value not in args:
            raise UserError(f"{where} must be one of {', '.join(map(repr, args))}, got {value!r}")
        return value
    if annotation is Any:
        return value
    if annotation is bool:
        if not isinstance(value, bool):
            raise UserError(f"{where} must be true or false, got {value!r}")
        return value
    if annotation is int:
        if isinstance(value, bool) or not isinstance(value, int):
            if isinstance(value, float) and value.is_integer():
                return int(value)
            raise UserError(f"{where} must be an integer, got {value!r}")
        return value
    if annotation is float:
        if isinstance(value, bool):
            raise UserError(f"{where} must be a number, got {value!r}")
        if isinstance(value, (int, float)):
            return float(value)
        if isinstance(value, str):  # YAML 1.1 reads "1e-3" as a string
            try:
                return float(value)
            except ValueError:
                pass
        raise UserError(f"{where} must be a number, got {value!r}")
    if annotation is str:
        if not isinstance(value, str):
            raise UserError(f"{where} must be a string, got {value!r}")
        return value
    return value


def build_dataclass(cls: type, values: Mapping[str, Any], where: str | None = None):
    """Instantiate a (frozen) dataclass from a mapping, rejecting unknown keys and out-of-range values by name
    (`where` prefixes the names in messages; default: the class name without 'Config', e.g. sac, run)."""
    where = where or (cls.__name__.removesuffix("Config").lower() or "config")
    hints = typing.get_type_hints(cls)
    fields = {f.name: f for f in dataclasses.fields(cls) if f.init}
    kwargs = {}
    for key, value in values.items():
        if key not in fields:
            raise UserError(
                f"unknown config key {where}.{key}{did_you_mean(key, list(fields))}; "
                f"accepted: {', '.join(sorted(fields))}"
            )
        kwargs[key] = _coerce(value, hints[key], f"{where}.{key}")
        check_range(key, kwargs[key], f"{where}.{key}")
    try:
        obj = cls(**kwargs)
    except (TypeError, ValueError) as exc:
        raise UserError(f"{where}: {exc}") from None
    return obj


def to_plain(obj: Any) -> Any:
    """Dataclass -> plain dict/list tree for YAML/JSON."""
    if dataclasses.is_dataclass(obj):
        return {f.name: to_plain(getattr(obj, f.name)) for f in dataclasses.fields(obj)}
    if isinstance(obj, (list, tuple)):
        return [to_plain(v) for v in obj]
    if isinstance(obj, dict):
        return {k: to_plain(v) for k, v in obj.items()}
    return obj


def positive(where: str, **values: float | None) -> None:
    """Raise a UserError for the first value that is not > 0 (used in __post_init__); None (unset) passes."""
    for name, value in values.items():
        if value is not None and not value > 0:  # `not >`: NaN fails too
            raise UserError(f"{where}.{name} must be > 0, got {value!r}")


# -- value ranges, checked for every key wherever a config is resolved --------------------------
# A rule per name pattern, so that every algorithm's fields are checked alike without a check per
# class: learning rates and sizes must be > 0, decays >= 0, fractions in [0, 1], every number finite.
# Counts where 0 is meaningful (learning_starts, reward_clamp = no clamp, ...) match no rule.
POSITIVE_COUNTS = {"agent_trajs", "epochs", "max_epochs", "chunk", "iterations_per_call", "updates_per_iteration",
                   "patience", "snippet_length", "pref_levels", "pref_episodes_per_level", "n_interpolations",
                   "n_features", "bottleneck", "policy_backups", "disc_every", "max_reward_updates",
                   "beta_rounds", "expert_resample", "buffer_size", "n_critics", "update_every", "eval_episodes",
                   "n_expert_trajs", "total_steps", "eval_every", "checkpoint_every"}
NON_NEGATIVE = {"agent_window", "reward_clamp", "disc_clamp", "reward_bound", "grad_penalty", "gp_weight", "ent_weight", "l2_weight",
                "pref_weight", "chi_alpha", "mu_init", "mu_min", "mu_max", "epsilon", "alpha", "learning_starts",
                "prior_variance", "refine_scale", "target_distance", "bound_scale", "scale_factor"}
FRACTIONS = {"holdout_fraction", "reset_prob", "beta_decay"}  # (sac.tau and gamma: SACConfig checks them)
# Hard limits that keep a typo from allocating the machine away (a 1e13-row buffer, a 1e12 batch), checked where
# the config resolves, before a run folder is written. Each is far above any real setting:
#  total_steps 1e9: a billion env steps is years of one core here (MuJoCo SAC: ~100 steps/s) and days of a cluster;
#  eval_episodes 10,000: each is one environment stepped in lock-step (its memory and a simulator each);
#  learning rates 10: above it Adam's steps leave float32's range within a few updates (1e308 does not even
#  convert to a float32 tensor).
#  any other count (gradient steps per reward step, episodes per reward step, epochs, ...) 1e9: a billion of
#  anything per iteration is, like total_steps, years of one core (an episode count is also checked against
#  memory where the task is known, irlbench.core.resolve).
UPPER_LIMITS = {"buffer_size": 100_000_000, "batch_size": 1_000_000, "hidden_sizes": 65_536,
                "total_steps": 1_000_000_000, "eval_episodes": 10_000}
MAX_COUNT = 1_000_000_000
MAX_LEARNING_RATE = 10.0
MAX_SEEDS = 10_000  # seeds of one suite (a sweep plans a run folder per seed, algorithm and task)


def physical_memory() -> int:
    """Bytes of memory this machine has (a 16 GiB guess where the OS does not say)."""
    try:
        return int(os.sysconf("SC_PHYS_PAGES") * os.sysconf("SC_PAGE_SIZE"))
    except (ValueError, OSError, AttributeError):
        return 16 * 2 ** 30


# A network's float32 weights are held ~16 times over (weights, gradients, Adam's two moments, target copies,
# twin critics, a checkpoint being written): a hidden stack may hold at most memory / (4 bytes x 16) / 4
# parameters, so four networks of the largest allowed size still fit (24 GiB here: ~100M parameters each; a
# 1024x1024 MLP has ~1M).
def max_network_parameters() -> int:
    """The weights one hidden stack may hold on this machine (see the comment above)."""
    return physical_memory() // (4 * 16 * 4)


def check_hidden_sizes(value: tuple, where: str) -> None:
    """Each width positive and within the limit, and the stack's weights within what this machine can hold."""
    for i, width in enumerate(value):
        if not isinstance(width, int) or isinstance(width, bool) or width <= 0:
            raise UserError(f"{where}[{i}] must be a positive layer width, got {width!r}")
        if width > UPPER_LIMITS["hidden_sizes"]:
            raise UserError(f"{where}[{i}] = {width} is above the limit {UPPER_LIMITS['hidden_sizes']:,}")
    weights = sum(a * b for a, b in zip(value, value[1:]))
    if weights > max_network_parameters():
        raise UserError(f"{where} = {list(value)} holds {weights:,} weights between its hidden layers, above the "
                        f"{max_network_parameters():,} this machine can hold ({physical_memory() / 2 ** 30:.0f} GiB "
                        "for weights, gradients, optimiser moments and target copies)")


def _is_rate(name: str) -> bool:
    return name == "lr" or name.endswith("_lr") or name.startswith("lr_")


def _is_positive_count(name: str) -> bool:
    return (name in POSITIVE_COUNTS or name.endswith("batch_size")
            or (name.endswith("_steps") and name != "learning_starts"))


# the hidden layers' activations a config may name (irlbench.sac.networks.ACTIVATIONS builds them)
ACTIVATION_NAMES = ("elu", "leaky_relu", "relu", "tanh")


def check_range(name: str, value: Any, where: str) -> None:
    """One-line UserError when a config value is outside what its name allows (see the rules above)."""
    if value is None or isinstance(value, bool):
        return
    if isinstance(value, tuple):
        if name.endswith("hidden_sizes"):
            check_hidden_sizes(value, where)
        return
    if isinstance(value, str):
        if name.endswith("activation"):
            if value not in ACTIVATION_NAMES:
                raise UserError(f"{where} must be one of {', '.join(ACTIVATION_NAMES)}, got {value!r}"
                                f"{did_you_mean(value, list(ACTIVATION_NAMES))}")
        return
    if not isinstance(value, (int, float)):
        return
    if isinstance(value, float) and not math.isfinite(value):
        raise UserError(f"{where} must be a finite number, got {value!r}")
    if (_is_rate(name) or _is_positive_count(name)) and value <= 0:
        raise UserError(f"{where} must be > 0, got {value!r}")
    if _is_rate(name) and value > MAX_LEARNING_RATE:
        raise UserError(f"{where} = {value!r} is above the limit {MAX_LEARNING_RATE} (a typo? Adam's steps would "
                        "leave float32's range)")
    if name in NON_NEGATIVE and value < 0:
        raise UserError(f"{where} must be >= 0, got {value!r}")
    if name in FRACTIONS and not 0 <= value <= 1:
        raise UserError(f"{where} must lie in [0, 1], got {value!r}")
    if "weight_decay" in name and value < 0:
        raise UserError(f"{where} must be >= 0, got {value!r}")
    limit = UPPER_LIMITS.get(name) or (UPPER_LIMITS["batch_size"] if name.endswith("batch_size") else None) or \
        (MAX_COUNT if _is_positive_count(name) else None)
    if limit is not None and value > limit:
        what = {"buffer_size": "allocate that many transitions", "total_steps": "train for years",
                "eval_episodes": "build that many evaluation environments"}.get(
            name, "allocate a batch that large" if name.endswith("batch_size") else "loop that many times")
        shown = f"{value:,}" if abs(value) < 1e15 else f"{float(value):.3g}"
        raise UserError(f"{where} = {shown} is above the limit {limit:,} (a typo? it would {what})")


def same_config(stored: Any, current: Any) -> bool:
    """Equal configs, where an option added after the run was stored counts as equal if it is off (None,
    False, empty): runs folders of earlier versions resume rather than being refused."""
    if isinstance(stored, dict) and isinstance(current, dict):
        return all(k in current and same_config(stored[k], current[k]) for k in stored) and \
            all(not current[k] for k in current.keys() - stored.keys())
    return stored == current
