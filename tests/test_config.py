import dataclasses

import pytest
from hypothesis import given
from hypothesis import strategies as st

from irlbench.common.config import build_dataclass, deep_merge, load_yaml, parse_set_overrides, to_plain
from irlbench.common.errors import UserError
from irlbench.core import registry
from irlbench.core.resolve import algorithm_yaml, resolve_config
from irlbench.envs import get_task, task_names
from irlbench.sac.agent import SACConfig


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


BUILT_IN = [name for name in registry.ALGORITHMS]


@pytest.mark.parametrize("algo", BUILT_IN)
def test_code_defaults_are_the_one_source_and_the_yaml_holds_only_deviations(algo):
    """The YAML's `default:` block holds only shared SAC/run settings (a registry variant's preset aside), so
    `Config()` is what a run on a task without its own block resolves to; a task block's values each differ
    from what they override (no restated defaults)."""
    entry = registry.get_algorithm_entry(algo)
    cls = registry.load_algorithm_class(algo)
    layers = algorithm_yaml(algo)
    method_keys = {k: v for k, v in layers.get("default", {}).items() if k not in ("sac", "run")}
    assert method_keys == dict(entry.preset), f"{algo}.yaml default block restates method settings: {method_keys}"
    base = to_plain(build_dataclass(cls.Config, dict(entry.preset), algo))
    for task in task_names():
        block = {k: v for k, v in layers.get(task, {}).items() if k not in ("sac", "run")}
        if entry.tabular != (get_task(task).expert.algo == "exact"):
            continue
        resolved = to_plain(resolve_config(algo, task, 0).algorithm)
        assert {k: v for k, v in resolved.items() if k not in block} == {k: v for k, v in base.items() if k not in block}
        restated = [k for k in block if to_plain(build_dataclass(cls.Config, {**entry.preset, k: block[k]}, algo))[k]
                    == base[k]]
        assert not restated, f"{algo}.yaml {task}: {restated} restate the code default"


def test_the_cost_estimate_counts_the_budget_a_run_resolves_to():
    """bc's YAML budget (10000 updates) and a suite's run.total_steps, not the task's default budget."""
    from irlbench.suite import sweep

    offline = sweep.estimate([sweep.RunSpec("bc", "Pendulum-v1", 0, None, {})])
    assert offline["offline_runs"] == 1
    assert "1 offline, whose gradient updates the hours leave out" in sweep.describe_cost(offline, 1)
    est = sweep.estimate([sweep.RunSpec("gail", "Pendulum-v1", 0, None, {"run": {"total_steps": 1234}})])
    assert est["env_steps"] == 1234


def test_the_cost_estimate_leaves_out_what_the_results_folder_has_done(tmp_path):
    """A resumed sweep's estimate: complete runs cost nothing, a partial one its rest (from its status
    counters, else its last evaluation row), a damaged one counts in full."""
    import json

    from irlbench.run.folder import run_dir
    from irlbench.suite import sweep

    runs = [sweep.RunSpec("gail", "Pendulum-v1", seed, 1000, {}) for seed in range(4)]

    def folder(seed: int):
        path = run_dir(tmp_path, "s", "gail", "Pendulum-v1", seed)
        path.mkdir(parents=True)
        return path

    (folder(0) / "status.json").write_text(json.dumps({"status": "complete", "progress": 1000}))
    (folder(1) / "status.json").write_text(json.dumps({"status": "interrupted", "progress": 400}))
    killed = folder(2)  # SIGKILLed while running: no counters, its evaluations say how far it got
    (killed / "status.json").write_text(json.dumps({"status": "running"}))
    (killed / "evals.csv").write_text("algo,task,seed,iteration,env_steps\ngail,Pendulum-v1,2,1,0\ngail,Pendulum-v1,2,3,250\n")
    fresh = sweep.estimate(runs)
    assert fresh["env_steps"] == 4000 and fresh["complete_runs"] == 0
    assert [sweep.run_progress(r, "s", tmp_path) for r in runs] == [("complete", 0), ("partial", 400),
                                                                    ("partial", 250), ("new", 0)]
    left = sweep.estimate(runs, tmp_path, "s")
    assert left["env_steps"] == 600 + 750 + 1000
    assert left["hours"] < fresh["hours"]
    assert "4 runs (1 complete, 2 to resume), 2,350 env steps left" in sweep.describe_cost(left, 1)
    (folder(3) / "status.json").write_text("{not json")
    assert sweep.run_progress(runs[3], "s", tmp_path) == ("new", 0)


def test_the_cost_estimate_says_when_its_speeds_were_measured_on_another_machine(tmp_path, monkeypatch):
    import irlbench.sac.runtime as runtime
    from irlbench.suite import sweep

    assert runtime.cpu_model("processor\t: 0\nmodel name\t: AMD EPYC 9B14\nflags : avx2\n") == "AMD EPYC 9B14"
    (tmp_path / sweep.SPEED_FILE).write_text("env_steps_per_s: {Pendulum-v1: 1000.0}\nmachine: Intel Xeon 8481C\n")
    monkeypatch.setattr(sweep, "TABLES_DIR", tmp_path)
    runs = [sweep.RunSpec("gail", "Pendulum-v1", 0, 3600, {})]
    monkeypatch.setattr(sweep, "cpu_model", lambda: "Intel Xeon 8481C")
    same = sweep.describe_cost(sweep.estimate(runs), 1)
    assert "~1 min of one core at this machine's measured speed" in same and "not this machine" not in same
    monkeypatch.setattr(sweep, "cpu_model", lambda: "AMD EPYC 9B14")
    other = sweep.describe_cost(sweep.estimate(runs), 1)
    assert "at the speeds measured on Intel Xeon 8481C (not this machine, AMD EPYC 9B14; `irlbench bench" in other
