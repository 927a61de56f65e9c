"""run.tensorboard: the evaluation rows and training metrics as TensorBoard scalars, equal to the run's files."""

import csv
import json

import pytest

from irlbench.cli import main

BC = ["run", "--algo", "bc", "--env", "Pendulum-v1", "--steps", "100", "--set", "updates_per_iteration=25",
      "--set", "run.eval_every=50", "--set", "run.eval_episodes=1", "--no-progress"]


def read_scalars(folder):
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    acc = EventAccumulator(str(folder / "tensorboard"))
    acc.Reload()
    return {tag: [(e.step, e.value) for e in acc.Scalars(tag)] for tag in acc.Tags()["scalars"]}


def test_tensorboard_scalars_equal_the_evaluation_rows_and_metrics(results):
    assert main([*BC, "--set", "run.tensorboard=true", "--results", str(results)]) == 0
    folder = results / "runs" / "bc" / "Pendulum-v1" / "seed0"
    scalars = read_scalars(folder)
    with open(folder / "evals.csv") as f:
        rows = list(csv.DictReader(f))
    assert [s for s, _ in scalars["eval/return_mean"]] == [int(r["updates"]) for r in rows] == [0, 50, 100]
    assert [v for _, v in scalars["eval/return_mean"]] == pytest.approx([float(r["return_mean"]) for r in rows], rel=1e-6)
    assert [v for _, v in scalars["eval/normalised"]] == pytest.approx([float(r["normalised"]) for r in rows], rel=1e-6)
    metrics = [json.loads(line) for line in (folder / "metrics.jsonl").read_text().splitlines()]
    name = next(k for k in metrics[0] if k not in ("iteration", "progress"))
    assert [s for s, _ in scalars[f"train/{name}"]] == [m["progress"] for m in metrics] == [25, 50, 75, 100]
    assert [v for _, v in scalars[f"train/{name}"]] == pytest.approx([m[name] for m in metrics], rel=1e-6)


def test_tensorboard_is_off_by_default_and_switching_it_on_does_not_refuse_a_finished_run(results, capsys):
    assert main([*BC, "--results", str(results)]) == 0
    folder = results / "runs" / "bc" / "Pendulum-v1" / "seed0"
    assert not (folder / "tensorboard").exists()
    assert main([*BC, "--set", "run.tensorboard=true", "--results", str(results)]) == 0  # logging only: same run
    assert "different config" not in capsys.readouterr().err


def test_a_suite_switch_turns_it_on_for_every_run(tmp_path):
    from irlbench.suite.specs import expand, load_suite

    path = tmp_path / "tb.yaml"
    path.write_text("algos: [bc, gail]\ntasks: [Pendulum-v1]\nseeds: [0]\ntensorboard: true\n"
                    "overrides: {gail: {run: {eval_episodes: 2}}}\n")
    runs = expand(load_suite(str(path)))
    assert [r.overrides["run"]["tensorboard"] for r in runs] == [True, True]
    assert runs[1].overrides["run"]["eval_episodes"] == 2


def test_without_the_package_the_option_is_a_one_line_error(results, monkeypatch, capsys):
    import builtins

    real_import = builtins.__import__

    def no_tensorboard(name, *args, **kwargs):
        if name == "tensorboard" or name.startswith("tensorboard."):
            raise ImportError("no tensorboard")
        return real_import(name, *args, **kwargs)

    monkeypatch.setattr(builtins, "__import__", no_tensorboard)
    assert main([*BC, "--set", "run.tensorboard=true", "--results", str(results)]) == 2
    assert "pip install 'irlbench[tensorboard]'" in capsys.readouterr().err
    assert not (results / "runs").exists()  # failed before the run folder was made
