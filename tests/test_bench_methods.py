"""`irlbench bench --methods`: each SAC-based method beside plain SAC, in turns, with its time split by phase,
and the per-method speeds the sweep's cost estimate reads. Timings are measured, never asserted as goals."""

import shutil
import time

import pytest

from irlbench.cli import main
from irlbench.suite.bench import ExclusiveSplit, method_bench


def test_nested_phases_are_exclusive_and_add_up_to_the_whole():
    split = ExclusiveSplit()
    start = time.perf_counter()
    split.enter("own")
    time.sleep(0.02)
    split.wrap("env", lambda: time.sleep(0.03))()
    split.wrap("sac_update", lambda: split.wrap("reward", lambda: time.sleep(0.01))())()
    split.exit()
    total = time.perf_counter() - start
    assert split.seconds["env"] == pytest.approx(0.03, abs=0.01)
    assert split.seconds["reward"] == pytest.approx(0.01, abs=0.01)
    assert split.seconds["sac_update"] < 0.005  # only its own time, not the reward inside it
    assert sum(split.seconds.values()) == pytest.approx(total, rel=0.05)
    assert split.wrap("env", lambda: 7)() == 7 and "env" in split.seconds  # outside an iteration: not counted


def test_a_method_beside_sac_splits_its_time_into_phases_that_sum_to_it():
    row = method_bench("gail", "Pendulum-v1", window=300)
    phases = sum(row[f"{p}_ms"] for p in ("env", "act", "sac_update", "reward", "own"))
    assert phases == pytest.approx(row["method_ms_per_step"], rel=0.02)
    assert row["ratio"] == pytest.approx(row["method_ms_per_step"] / row["sac_ms_per_step"], rel=0.01)
    assert row["sac_update_ms"] > 0 and row["reward_ms"] > 0 and row["env_ms"] > 0  # GAIL's reward inside SAC's update
    assert 0 < row["eval_share_max"] < 1 and row["sac_batch_size"] == 64  # table1's Pendulum SAC settings


def test_bench_methods_writes_rows_and_the_estimate_uses_them(tmp_path, monkeypatch, capsys):
    import irlbench.suite.bench as bench
    import irlbench.suite.cost as cost
    import irlbench.suite.specs as specs

    tables = tmp_path / "tables"
    tables.mkdir()
    for name in ("table1.yaml", "paper_table1.csv", "demo.yaml"):
        shutil.copy(specs.TABLES_DIR / name, tables / name)
    import yaml  # SAC's measured speeds only: the methods' are what this test writes

    speeds = yaml.safe_load((specs.TABLES_DIR / "measured_speed.yaml").read_text())
    (tables / "measured_speed.yaml").write_text(yaml.safe_dump({"env_steps_per_s": speeds["env_steps_per_s"]}))
    monkeypatch.setattr(specs, "TABLES_DIR", tables)
    monkeypatch.setattr("irlbench.common.files.REPO_ROOT", tmp_path)
    commits = iter(["abc123", "abc123-dirty"])  # HEAD as the bench starts, then as its own rows left the tree
    monkeypatch.setattr(bench, "git_commit", lambda: next(commits, "abc123-dirty"))
    before = cost.estimate([specs.RunSpec("gail", "Pendulum-v1", 0, 10_000, {})])
    assert before["methods_at_sac_speed"] == ["gail"]
    assert main(["bench", "--methods", "gail", "--tasks", "Pendulum-v1", "--window", "300", "--update-estimates"]) == 0
    out = capsys.readouterr().out
    assert "gail" in out and "x  (env" in out
    assert (tmp_path / "results" / "bench" / "methods.csv").read_text().startswith("algo,task,suite,window")
    after = cost.estimate([specs.RunSpec("gail", "Pendulum-v1", 0, 10_000, {})])
    assert after["methods_at_sac_speed"] == [] and after["hours"] > 0
    rate = cost.measured_method_speed()["gail"]["Pendulum-v1"]
    # the estimate names the code its rows measured, not the tree the bench's own rows then dirtied
    assert (tmp_path / "results" / "bench" / "methods.csv").read_text().splitlines()[-1].split(",")[-2] == "abc123"
    assert yaml.safe_load((tables / "measured_speed.yaml").read_text())["method_speeds_commit"] == "abc123"
    from irlbench.sac.runtime import cpu_model  # and the machine, so an estimate read elsewhere says so

    assert yaml.safe_load((tables / "measured_speed.yaml").read_text())["method_speeds_machine"] == cpu_model()
    assert after["hours"] == pytest.approx(10_000 / rate / 3600)
    # another task of the same method: its slowdown against SAC carried over to that task's SAC speed
    hop = cost.estimate([specs.RunSpec("gail", "Hopper-v4", 0, 10_000, {})])
    sac = cost.measured_speed()
    assert hop["hours"] == pytest.approx(10_000 / (sac["Hopper-v4"] * rate / sac["Pendulum-v1"]) / 3600)


@pytest.mark.parametrize("argv,fragment", [
    (["bench", "--methods", "bc"], "bc is not an online SAC-based method"),
    (["bench", "--methods", "gial"], "unknown algorithm 'gial'"),
    (["bench", "--methods", "gail", "--window", "0"], "--window must be a positive integer"),
])
def test_bench_methods_bad_input(argv, fragment, capsys):
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and fragment in err


def test_bench_sweep_times_one_worker_then_two_and_accounts_for_the_pool(tmp_path, monkeypatch):
    from irlbench.suite import bench

    monkeypatch.setattr(bench, "git_commit", lambda: "test")
    monkeypatch.setattr("irlbench.common.files.REPO_ROOT", tmp_path)
    out = bench.write_sweep_bench(runs=2, steps=100, workers=2)
    row = __import__("pandas").read_csv(out).iloc[-1]
    assert row["throughput_ratio"] == pytest.approx(row["wall_s_1_worker"] / row["wall_s_2_workers"])
    for tag, n in (("1_worker", 1), ("2_workers", 2)):
        assert row[f"run_wall_s_mean_{tag}"] > 0
        # the pool's share: the sweep's wall beyond its runs' own time shared among the workers
        assert row[f"pool_overhead_s_{tag}"] == pytest.approx(row[f"wall_s_{tag}"] - 2 * row[f"run_wall_s_mean_{tag}"] / n)
    assert row["commit"] == "test" and len(__import__("pandas").read_csv(out)) == 1


@pytest.mark.parametrize("argv,fragment", [
    (["bench", "--sweep", "--runs", "0"], "bench --sweep needs --runs >= 1"),
    (["bench", "--sweep", "--workers", "1"], "--workers >= 2"),
])
def test_bench_sweep_bad_input(argv, fragment, capsys):
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and fragment in err


def test_update_flops_counts_a_product_forward_and_backward_by_hand():
    import torch

    from irlbench.suite.bench import update_flops

    class OneLayer:
        w = torch.randn(8, 3, requires_grad=True)
        x = torch.randn(5, 8)

        def update(self):
            (self.x @ self.w).sum().backward()  # forward 2*5*8*3, the weight's gradient as many again

    assert update_flops(OneLayer()) == 4 * 5 * 8 * 3


def test_bench_flops_sets_a_method_beside_sac_at_its_settings(monkeypatch):
    import os

    from irlbench.suite import bench

    monkeypatch.setenv("IRLBENCH_NATIVE", "1")
    row = bench.method_flops("gail", "Pendulum-v1", {"sac": {"learning_starts": 50, "hidden_sizes": [16, 16]},
                                                    "disc_hidden_sizes": [16, 16]})
    # GAIL's update is SAC's on the discriminator's reward: the same products plus the reward's forward pass
    assert row["sac_mflop_per_update"] > 0 and 1.0 < row["flop_ratio"] < 1.5
    assert os.environ["IRLBENCH_NATIVE"] == "1"  # counted without the C++ kernels, then put back
