"""Settings files and values (irlbench/common/config.py): YAML reading, --set parsing, dataclass building."""

import pytest
from hypothesis import given
from hypothesis import strategies as st

from irlbench.common.config import build_dataclass, deep_merge, load_yaml, parse_set_overrides
from irlbench.common.errors import UserError
from irlbench.sac.agent import SACConfig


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










