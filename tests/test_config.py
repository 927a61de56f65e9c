import dataclasses

import pytest
from hypothesis import given
from hypothesis import strategies as st

from irlbench.config import build_dataclass, deep_merge, load_yaml, parse_set_overrides
from irlbench.errors import UserError
from irlbench.sac import SACConfig
from irlbench.trainer import resolve_config


def test_layers_default_task_block_and_overrides():
    cfg = resolve_config("bc", "Hopper-v4", 0, {"lr": 5e-4, "run": {"eval_every": 100}})
    assert cfg.algorithm.lr == 5e-4                      # --set wins
    assert cfg.run.total_steps == 50000                  # bc.yaml Hopper-v4 block
    assert cfg.run.eval_every == 100
    assert cfg.sac.batch_size == 100 and cfg.sac.lr == 1e-3 and not cfg.sac.learn_alpha  # task's IRL SAC block
    assert cfg.algorithm.hidden_sizes == (256, 256)


def test_steps_flag_sets_budget():
    assert resolve_config("bc", "Pendulum-v1", 0, steps=123).run.total_steps == 123


def test_unknown_key_names_it_and_the_accepted_ones():
    with pytest.raises(UserError, match=r"unknown config key bc\.lrr \(did you mean 'lr'\?\); accepted: .*batch_size"):
        resolve_config("bc", "Pendulum-v1", 0, {"lrr": 1})


def test_unknown_sac_key_and_ill_typed_value():
    with pytest.raises(UserError, match=r"unknown config key sac\.batchsize"):
        resolve_config("bc", "Pendulum-v1", 0, {"sac": {"batchsize": 3}})
    with pytest.raises(UserError, match=r"bc\.batch_size must be an integer, got 'big'"):
        resolve_config("bc", "Pendulum-v1", 0, {"batch_size": "big"})
    with pytest.raises(UserError, match=r"must be true or false"):
        build_dataclass(SACConfig, {"learn_alpha": "yes"})


def test_non_positive_budget_rejected():
    with pytest.raises(UserError, match=r"run.total_steps must be > 0"):
        resolve_config("bc", "Pendulum-v1", 0, steps=0)
    with pytest.raises(UserError, match=r"sac.batch_size must be > 0"):
        build_dataclass(SACConfig, {"batch_size": -1})


def test_configs_are_frozen():
    cfg = resolve_config("bc", "Pendulum-v1", 0)
    with pytest.raises(dataclasses.FrozenInstanceError):
        cfg.algorithm.lr = 1.0


def test_yaml_1_1_exponent_strings_become_floats():
    assert build_dataclass(SACConfig, {"lr": "1e-3"}).lr == 1e-3


def test_yaml_syntax_error_is_one_line(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("default:\n  lr: [1, 2\n")
    with pytest.raises(UserError) as info:
        load_yaml(bad)
    assert "YAML syntax error" in str(info.value) and "\n" not in str(info.value)


def test_set_parsing():
    assert parse_set_overrides(["lr=3e-4", "sac.batch_size=64", "hidden_sizes=[32, 32]", "learn_alpha=false"]) == {
        "lr": 3e-4, "sac": {"batch_size": 64}, "hidden_sizes": [32, 32], "learn_alpha": False}
    for bad in ["lr", "=3", "lr=[1,"]:
        with pytest.raises(UserError, match="malformed --set"):
            parse_set_overrides([bad])


def test_set_values_are_never_evaluated():
    assert parse_set_overrides(["x=__import__('os').getcwd()"]) == {"x": "__import__('os').getcwd()"}


@given(st.from_regex(r"[a-z][a-z_]{0,10}", fullmatch=True), st.integers(-10**9, 10**9))
def test_set_int_roundtrip(key, value):
    assert parse_set_overrides([f"{key}={value}"]) == {key: value}


@given(st.from_regex(r"[a-z]{1,5}", fullmatch=True), st.floats(allow_nan=False, allow_infinity=False, width=64))
def test_set_float_roundtrip(key, value):
    parsed = parse_set_overrides([f"{key}={value!r}"])[key]
    assert float(parsed) == value


@given(st.dictionaries(st.sampled_from("abc"), st.integers()), st.dictionaries(st.sampled_from("abc"), st.integers()))
def test_deep_merge_right_wins(a, b):
    merged = deep_merge(a, b)
    assert set(merged) == set(a) | set(b)
    assert all(merged[k] == b[k] for k in b)
