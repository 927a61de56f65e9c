"""Smoke test of every CLI verb, and one-line errors (exit 2, nothing written) for bad input."""

import json
import subprocess
import sys

import pytest

from irlbench.cli import main


def run_cli(*args):
    return subprocess.run([sys.executable, "-m", "irlbench.cli", *args], capture_output=True, text=True, timeout=300)


def test_list_shows_algorithms_tasks_and_demo_status(capsys):
    assert main(["list"]) == 0
    out = capsys.readouterr().out
    assert "bc " in out and "Hopper-v4" in out and "Humanoid-v4" in out
    assert "expert return" in out  # committed cheap-task demos are reported


def test_expert_is_instant_when_cached(capsys):
    import time

    t = time.perf_counter()
    assert main(["expert", "--env", "Pendulum-v1", "--no-progress"]) == 0
    assert time.perf_counter() - t < 10
    assert "25 demos" in capsys.readouterr().out


def test_a_plain_expert_call_returns_the_committed_expert_whatever_its_seed(capsys):
    from irlbench.data.files import demo_meta, load_npz
    from irlbench.envs import get_task

    task = get_task("Hopper-v4")
    meta = demo_meta(task)
    assert meta["seed"] != 0  # the committed Hopper expert is seed 4: a default of 0 would ask to retrain it
    assert main(["expert", "--env", "Hopper-v4", "--no-progress"]) == 0
    out = capsys.readouterr().out
    assert f"expert return {meta['expert_return_mean']:.1f}" in out
    lengths = load_npz(task.expert_dir / "demos.npz").episode_lengths
    short = int((lengths < 1000).sum())
    falls = (f"{short} end before the 1000-step horizon (shortest {int(lengths.min())})" if short
             else "all 1000 steps")
    gap = (" reached" if meta["expert_return_mean"] >= 3450 else f": short by {3450 - meta['expert_return_mean']:.1f}")
    assert f"{falls}; target 3450{gap}" in out  # the demos' falls and the gap to the target


def test_run_writes_the_run_folder(results, capsys):
    code = main(["run", "--algo", "bc", "--env", "Pendulum-v1", "--steps", "200", "--set", "updates_per_iteration=100",
                 "--set", "run.eval_every=100", "--set", "run.eval_episodes=2", "--results", str(results), "--no-progress"])
    assert code == 0
    folder = results / "runs" / "bc" / "Pendulum-v1" / "seed0"
    for name in ("config.yaml", "meta.json", "evals.csv", "metrics.jsonl", "checkpoint.pt", "status.json"):
        assert (folder / name).exists(), name
    meta = json.loads((folder / "meta.json").read_text())
    assert meta["versions"]["mujoco"] and meta["commit"] and "run" in meta["command"]
    rows = (folder / "evals.csv").read_text().splitlines()
    assert rows[0].startswith("algo,task,seed,iteration,env_steps,updates,wall_s,return_mean")
    assert len(rows) == 1 + 3  # evaluation at 0, 100, 200 updates
    assert json.loads((folder / "status.json").read_text())["status"] == "complete"
    assert "final return" in capsys.readouterr().out


def test_the_dry_run_names_run_folders_from_an_earlier_expert(tmp_path, monkeypatch, capsys):
    """Run folders written before the task's expert was replaced: the dry run says which, and that a partial one
    will not go on."""
    import irlbench.suite.specs as specs
    from irlbench.data.files import demo_meta
    from irlbench.envs import get_task

    (tmp_path / "tiny.yaml").write_text("algos: [bc]\ntasks: [Pendulum-v1]\nseeds: [0, 1, 2]\nsteps: {bc: 100}\n")
    monkeypatch.setattr(specs, "TABLES_DIR", tmp_path)
    today = demo_meta(get_task("Pendulum-v1"))["expert_return_mean"]
    for seed, status, expert in ((0, "complete", today - 40.0), (1, "interrupted", today - 40.0), (2, "complete", today)):
        folder = tmp_path / "res" / "tiny" / "bc" / "Pendulum-v1" / f"seed{seed}"
        folder.mkdir(parents=True)
        (folder / "status.json").write_text(json.dumps({"status": status, "progress": 50}))
        (folder / "meta.json").write_text(json.dumps({"demos": {"expert_return_mean": expert}}))
    assert main(["sweep", "--suite", "tiny", "--results", str(tmp_path / "res"), "--dry-run"]) == 0
    lines = capsys.readouterr().out.splitlines()
    then = f"expert return {today - 40.0:.1f}, committed now {today:.1f}"
    assert lines[0].endswith(f"seed 0  steps 100  complete on an earlier expert ({then})")
    assert lines[1].endswith(f"seed 1  steps 100  started on an earlier expert ({then}): refused on resume")
    assert lines[2].endswith("seed 2  steps 100  complete")
    assert lines[-1].startswith("2 run folders from an earlier expert than the committed one")


def test_sweep_table_and_plot(results, tmp_path, monkeypatch, capsys):
    import irlbench.suite.specs as specs

    (tmp_path / "tiny.yaml").write_text(
        "algos: [bc]\ntasks: [Pendulum-v1]\nseeds: [0, 1]\nsteps: {bc: 100}\n"
        "overrides: {bc: {updates_per_iteration: 50, run: {eval_every: 50, eval_episodes: 2}}}\n")
    monkeypatch.setattr(specs, "TABLES_DIR", tmp_path)
    assert main(["sweep", "--suite", "tiny", "--dry-run"]) == 0
    assert main(["sweep", "--workers", "1", "--suite", "tiny", "--results", str(results)]) == 0
    assert len(list((results / "tiny").glob("bc/Pendulum-v1/seed*/evals.csv"))) == 2
    out_md = tmp_path / "tiny.md"
    assert main(["table", "tiny", "--results", str(results), "--out", str(out_md)]) == 0
    text = out_md.read_text()
    assert "| Pendulum-v1 |" in text and " ± " in text and "runtime per iteration" in text
    assert main(["plot", "curves", "--suite", "tiny", "--results", str(results), "--out", str(tmp_path / "c")]) == 0
    assert (tmp_path / "c.png").stat().st_size > 1000 and (tmp_path / "c.pdf").exists()
    # one method's logged training metrics per seed beside its evaluations; a bad choice names what is there
    logged = json.loads((results / "tiny" / "bc" / "Pendulum-v1" / "seed0" / "metrics.jsonl").read_text().splitlines()[-1])
    metric = next(k for k, v in logged.items() if k not in ("iteration", "progress") and isinstance(v, float))
    assert main(["plot", "metrics", "--suite", "tiny", "--algo", "bc", "--metric", metric, "--results", str(results),
                 "--out", str(tmp_path / "m")]) == 0
    assert (tmp_path / "m.png").stat().st_size > 1000 and (tmp_path / "m.pdf").exists()
    capsys.readouterr()
    for args, message in ((["--algo", "gail"], "--algo 'gail' has no runs there; methods with runs under"),
                          ([], "--algo is required for `plot metrics`"),
                          (["--algo", "bc", "--env", "Hopper-v4"], "--env 'Hopper-v4' has no bc runs; its tasks: Pendulum-v1"),
                          (["--algo", "bc", "--metric", "nope"], f"bc on Pendulum-v1 logged no metric 'nope'; it logged: {metric}")):
        assert main(["plot", "metrics", "--suite", "tiny", "--results", str(results), "--out", str(tmp_path / "x"), *args]) == 2
        assert message in capsys.readouterr().err
    assert not (tmp_path / "x.png").exists()


BAD_INPUTS = [
    (["run", "--algo", "bcc", "--env", "Pendulum-v1"], "unknown algorithm 'bcc' (did you mean 'bc'?); accepted: airl, apprenticeship, bc"),
    (["run", "--algo", "bc", "--env", "Hopper-v9"], "unknown task 'Hopper-v9' (did you mean 'Hopper-v5'?)"),
    (["run", "--algo", "bc", "--env", "Pendulum-v1", "--set", "lr"], "malformed --set 'lr'"),
    (["run", "--algo", "bc", "--env", "Pendulum-v1", "--set", "lrate=1"], "unknown config key bc.lrate"),
    (["run", "--algo", "bc", "--env", "Pendulum-v1", "--set", "batch_size=x"], "bc.batch_size must be an integer"),
    (["run", "--algo", "bc", "--env", "Pendulum-v1", "--steps", "0"], "--steps must be a positive integer"),
    (["run", "--algo", "bc", "--env", "Pendulum-v1", "--set", "run.demos=/nonexistent/d.npz"], "does not exist"),
    (["expert", "--env", "Pendulm-v1"], "unknown task 'Pendulm-v1' (did you mean 'Pendulum-v1'?)"),
    (["expert", "--env", "Pendulum-v1", "--algo", "sac", "--sac", "lrate=1"],
     "unknown config key task[Pendulum-v1].expert.sac.lrate (did you mean 'lr'?)"),
    (["expert", "--env", "Pendulum-v1", "--algo", "sac", "--sac", "lr"], "malformed --sac 'lr'"),
    (["expert", "--env", "Hopper-v4", "--algo", "ppo", "--sac", "lr=1e-3"], "--sac sets a SAC expert's training"),
    (["table", "nosuchsuite"], "unknown suite 'nosuchsuite'"),
]


@pytest.mark.parametrize("args,message", BAD_INPUTS)
def test_bad_input_one_line_exit_2(args, message, results, capsys):
    code = main([*args, *(["--results", str(results)] if args[0] in ("run", "table") else [])])
    err = capsys.readouterr().err
    assert code == 2
    assert message in err, err
    assert err.count("\n") == 1 and "Traceback" not in err
    assert not (results / "runs").exists()  # nothing partially written


def test_corrupt_and_foreign_demos(results, tmp_path, capsys):
    from tests.conftest import make_demos

    corrupt = tmp_path / "corrupt.npz"
    corrupt.write_bytes(b"PK\x03\x04 not really a zip")  # zip magic, broken body
    foreign = tmp_path / "foreign.npz"
    make_demos(obs_dim=11, act_dim=3, task="Hopper-v4").save(foreign)
    for path, message in [(corrupt, "corrupt or truncated demo file"), (foreign, "recorded on task 'Hopper-v4'")]:
        code = main(["run", "--algo", "bc", "--env", "Pendulum-v1", "--set", f"run.demos={path}", "--results", str(results)])
        err = capsys.readouterr().err
        assert code == 2 and message in err and err.count("\n") == 1
    assert not (results / "runs").exists()


def test_console_script_entry_point_and_debug_traceback():
    proc = run_cli("run", "--algo", "nope", "--env", "Pendulum-v1")
    assert proc.returncode == 2 and proc.stderr.startswith("irlbench: error: unknown algorithm")
    proc = run_cli("--debug", "run", "--algo", "nope", "--env", "Pendulum-v1")
    assert proc.returncode != 0 and "Traceback" in proc.stderr


def test_pin_and_bench_verbs(tmp_path, monkeypatch, capsys):
    import irlbench.suite.specs as specs

    assert main(["pin"]) == 0
    assert "pinned (floor 0.8" in capsys.readouterr().out
    monkeypatch.setattr(specs, "TABLES_DIR", tmp_path)
    assert main(["bench", "--speed", "--tasks", "Pendulum-v1", "--steps", "50", "--update-estimates"]) == 0
    assert "Pendulum-v1" in (tmp_path / "measured_speed.yaml").read_text()


def test_run_with_a_users_algorithm_file(results, tmp_path):
    """`run --config`: a YAML in algorithms/<algo>.yaml's format replaces the packaged one; its task block wins
    over its default block, and --set over both (the resolved values land in the run's config.yaml)."""
    import yaml

    mine = tmp_path / "my_bc.yaml"
    mine.write_text("default: {lr: 5.0e-4, updates_per_iteration: 50}\nPendulum-v1: {batch_size: 32}\n")
    code = main(["run", "--algo", "bc", "--env", "Pendulum-v1", "--steps", "100", "--config", str(mine),
                 "--set", "updates_per_iteration=25", "--set", "run.eval_every=50", "--set", "run.eval_episodes=1",
                 "--results", str(results), "--no-progress"])
    assert code == 0
    stored = yaml.safe_load((results / "runs" / "bc" / "Pendulum-v1" / "seed0" / "config.yaml").read_text())
    assert stored["algorithm"]["lr"] == 5.0e-4 and stored["algorithm"]["batch_size"] == 32
    assert stored["algorithm"]["updates_per_iteration"] == 25


def test_sweep_table_and_plot_take_a_suite_file_by_its_path(results, tmp_path):
    suite = tmp_path / "elsewhere" / "my-suite.yaml"
    suite.parent.mkdir()
    suite.write_text("algos: [bc]\ntasks: [Pendulum-v1]\nseeds: [0]\nsteps: {bc: 50}\n"
                     "overrides: {bc: {updates_per_iteration: 50, run: {eval_every: 50, eval_episodes: 1}}}\n")
    assert main(["sweep", "--workers", "1", "--suite", str(suite), "--results", str(results)]) == 0
    assert (results / "my-suite" / "bc" / "Pendulum-v1" / "seed0" / "evals.csv").exists()  # named by the file's stem
    assert main(["table", str(suite), "--results", str(results), "--out", str(tmp_path / "t")]) == 0
    assert "bc" in (tmp_path / "t.md").read_text()
    assert main(["plot", "curves", "--suite", str(suite), "--results", str(results), "--out", str(tmp_path / "c")]) == 0
    assert (tmp_path / "c.png").exists()


def test_a_sweep_spreads_over_the_usable_cores_by_default(monkeypatch, capsys):
    import os

    from irlbench.suite.commands import sweep_workers

    monkeypatch.setattr(os, "sched_getaffinity", lambda pid: {0, 1, 2}, raising=False)
    assert sweep_workers(None) == 3 and sweep_workers(5) == 5
    assert main(["sweep", "--suite", "demo", "--dry-run"]) == 0
    assert "with 3 workers)" in capsys.readouterr().out  # the dry run's estimate is for the default workers
    assert main(["sweep", "--suite", "demo", "--workers", "0", "--dry-run"]) == 2
    assert "--workers must be a positive integer, got 0" in capsys.readouterr().err


def test_a_sweep_runs_only_the_named_runs_in_their_order(capsys, tmp_path):
    # an empty results root: the committed results/table1-cpu runs would count as complete
    assert main(["sweep", "--suite", "table1", "--scale", "cpu", "--only", "gail:Hopper-v4:2", "--only",
                 "bc:*:3", "--only", "bc:Hopper-v4", "--dry-run", "--results", str(tmp_path)]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert [line.split()[:4] for line in lines[:-1]] == [
        ["gail", "Hopper-v4", "seed", "2"], ["bc", "Hopper-v4", "seed", "3"], ["bc", "Hopper-v4", "seed", "0"],
        ["bc", "Hopper-v4", "seed", "1"], ["bc", "Hopper-v4", "seed", "2"], ["bc", "Hopper-v4", "seed", "4"]]
    assert lines[-1].startswith("suite table1-cpu: 6 runs (5 offline")


def test_version_names_the_installed_package(capsys):
    from importlib.metadata import version

    from irlbench.cli import main

    with pytest.raises(SystemExit) as done:
        main(["--version"])
    assert done.value.code == 0 and capsys.readouterr().out.strip() == f"irlbench {version('irlbench')}"
