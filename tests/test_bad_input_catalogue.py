"""The bad-input catalogue: every malformed input gets one line naming the problem, exit code 2,
no traceback, and nothing written to the results folder."""

import pickle

import numpy as np
import pytest

from irlbench.cli import main
from tests.conftest import make_demos

ZIP_JUNK = b"PK\x03\x04" + b"junk" * 10
RUN = ["run", "--algo", "bc", "--env", "Pendulum-v1", "--steps", "10"]


def demo_file(tmp_path, name, mutate=None, raw: bytes | None = None, task="Pendulum-v1", obs_dim=3, act_dim=1):
    path = tmp_path / f"{name}.npz"
    if raw is not None:
        path.write_bytes(raw)
        return path
    demos = make_demos(task=task, obs_dim=obs_dim, act_dim=act_dim)
    if mutate:
        mutate(demos)
    arrays = {k: getattr(demos, k) for k in ("observations", "actions", "rewards", "terminations", "truncations",
                                             "episode_lengths")}
    arrays["meta_json"] = np.array('{"task": %s}' % ("null" if task is None else f'"{task}"'))
    np.savez(path, **arrays)
    return path


def good_bytes(tmp_path):
    path = tmp_path / "good.npz"
    make_demos().save(path)
    return path.read_bytes()


def setf(d, name, value):
    setattr(d, name, value)


CATALOGUE = [
    # (id, argv builder(tmp_path) -> list, expected fragment)
    ("garbage-demo-file", lambda t: RUN + ["--set", f"run.demos={demo_file(t, 'g', raw=b'not a zip at all')}"], "not an .npz file"),
    ("zip-lookalike", lambda t: RUN + ["--set", "run.demos=" + str(demo_file(t, "z", raw=ZIP_JUNK))], "corrupt or truncated"),
    ("truncated-demo-file", lambda t: RUN + ["--set", f"run.demos={demo_file(t, 't', raw=good_bytes(t)[:300])}"], "corrupt or truncated"),
    ("nan-observations", lambda t: RUN + ["--set", f"run.demos={demo_file(t, 'n', lambda d: d.observations.__setitem__((0, 0), np.nan))}"], "observations contains NaN"),
    ("inf-rewards", lambda t: RUN + ["--set", f"run.demos={demo_file(t, 'i', lambda d: d.rewards.__setitem__(2, np.inf))}"], "rewards contains NaN or inf"),
    ("wrong-shape", lambda t: RUN + ["--set", f"run.demos={demo_file(t, 's', lambda d: setf(d, 'actions', d.actions[:-2]))}"], "actions has shape"),
    ("int-actions", lambda t: RUN + ["--set", f"run.demos={demo_file(t, 'd', lambda d: setf(d, 'actions', d.actions.astype(np.int64)))}"], "actions must be floating point"),
    ("float-terminations", lambda t: RUN + ["--set", f"run.demos={demo_file(t, 'f', lambda d: setf(d, 'terminations', d.terminations.astype(np.float32)))}"], "terminations must be boolean"),
    ("negative-lengths", lambda t: RUN + ["--set", f"run.demos={demo_file(t, 'l', lambda d: setf(d, 'episode_lengths', -d.episode_lengths))}"], "episode_lengths must be"),
    ("demos-from-another-task", lambda t: RUN + ["--set", f"run.demos={demo_file(t, 'h', task='Hopper-v4', obs_dim=11, act_dim=3)}"], "recorded on task 'Hopper-v4'"),
    ("obs-dim-mismatch", lambda t: RUN + ["--set", f"run.demos={demo_file(t, 'o', task=None, obs_dim=5)}"], "observations have dim 5"),
    ("raw-pickle", lambda t: RUN + ["--set", f"run.demos={demo_file(t, 'p', raw=pickle.dumps({'observations': [1]}))}"], "holds a pickle"),
    ("missing-demo-file", lambda t: RUN + ["--set", f"run.demos={t / 'absent.npz'}"], "does not exist"),
    ("unknown-minari-dataset", lambda t: RUN + ["--set", "run.demos=minari:nobody/nothing-v0"], "cannot load Minari dataset"),
    ("unknown-algorithm", lambda t: ["run", "--algo", "gial", "--env", "Pendulum-v1"], "unknown algorithm 'gial' (did you mean 'gail'?)"),
    ("unknown-task", lambda t: ["run", "--algo", "bc", "--env", "Walker-v4"], "unknown task 'Walker-v4'"),
    ("unknown-config-key", lambda t: RUN + ["--set", "learning_rate=1"], "unknown config key bc.learning_rate"),
    ("unknown-sac-key", lambda t: ["run", "--algo", "gail", "--env", "Pendulum-v1", "--set", "sac.lr_actor=1"], "unknown config key sac.lr_actor"),
    ("unknown-run-key", lambda t: RUN + ["--set", "run.budget=5"], "unknown config key run.budget"),
    ("ill-typed-int", lambda t: RUN + ["--set", "batch_size=large"], "bc.batch_size must be an integer"),
    ("ill-typed-bool", lambda t: ["run", "--algo", "gail", "--env", "Pendulum-v1", "--set", "absorbing=maybe"], "gail.absorbing must be true or false"),
    ("ill-typed-list", lambda t: RUN + ["--set", "hidden_sizes=wide"], "bc.hidden_sizes must be a list"),
    ("bad-choice", lambda t: ["run", "--algo", "piro", "--env", "Pendulum-v1", "--set", "variant=as_written"], "piro.variant must be"),
    ("bad-shaping", lambda t: ["run", "--algo", "rank_pal", "--env", "Pendulum-v1", "--set", "shaping=cubic"], "unknown shaping 'cubic'"),
    ("set-without-equals", lambda t: RUN + ["--set", "lr"], "malformed --set 'lr'"),
    ("set-empty-key", lambda t: RUN + ["--set", "=3"], "malformed --set '=3'"),
    ("set-bad-yaml", lambda t: RUN + ["--set", "hidden_sizes=[1,"], "is not a YAML scalar"),
    ("zero-budget", lambda t: ["run", "--algo", "bc", "--env", "Pendulum-v1", "--steps", "0"], "--steps must be a positive integer"),
    ("negative-budget", lambda t: ["run", "--algo", "bc", "--env", "Pendulum-v1", "--steps", "-5"], "--steps must be a positive integer"),
    ("zero-eval-interval", lambda t: RUN + ["--set", "run.eval_every=0"], "run.eval_every must be > 0"),
    ("negative-batch", lambda t: ["run", "--algo", "gail", "--env", "Pendulum-v1", "--set", "sac.batch_size=-1"], "sac.batch_size must be > 0"),
    ("unknown-suite", lambda t: ["sweep", "--suite", "table9"], "unknown suite 'table9'"),
    ("unknown-expert-task", lambda t: ["expert", "--env", "Hoper-v4"], "unknown task 'Hoper-v4' (did you mean 'Hopper-v4'?)"),
]


@pytest.mark.parametrize("name,argv,fragment", CATALOGUE, ids=[c[0] for c in CATALOGUE])
def test_catalogue(name, argv, fragment, tmp_path, capsys):
    results = tmp_path / "results"
    args = argv(tmp_path)
    if args[0] == "run":
        args = args + ["--results", str(results)]
    code = main(args)
    err = capsys.readouterr().err
    assert code == 2, err
    assert err.startswith("irlbench: error: ") and fragment in err, err
    assert err.count("\n") == 1 and "Traceback" not in err
    assert not results.exists()


def test_unwritable_results_folder(tmp_path, capsys):
    blocker = tmp_path / "results"
    blocker.write_text("a file where the results folder should be")
    code = main(RUN + ["--results", str(blocker)])
    err = capsys.readouterr().err
    assert code == 2 and "cannot write the run folder" in err and err.count("\n") == 1
    assert blocker.read_text().startswith("a file")


def test_yaml_syntax_error_in_a_suite_file(tmp_path, monkeypatch, capsys):
    import irlbench.sweep as sweep

    (tmp_path / "broken.yaml").write_text("algos: [bc\ntasks: x\n")
    monkeypatch.setattr(sweep, "TABLES_DIR", tmp_path)
    assert main(["sweep", "--suite", "broken"]) == 2
    err = capsys.readouterr().err
    assert "YAML syntax error" in err and "broken.yaml" in err and err.count("\n") == 1


def test_divergence_stops_with_a_message_and_keeps_the_checkpoint(tmp_path, monkeypatch, capsys):
    import json

    import torch

    from irlbench.algorithms import bc

    results = tmp_path / "results"
    calls = {"n": 0}
    original = bc.bc_loss

    def exploding(*args, **kwargs):
        calls["n"] += 1
        loss, parts = original(*args, **kwargs)
        return (loss * float("nan"), parts) if calls["n"] > 250 else (loss, parts)

    monkeypatch.setattr(bc, "bc_loss", exploding)
    code = main(RUN[:-1] + ["1000", "--set", "updates_per_iteration=100", "--set", "run.eval_every=200",
                            "--set", "run.eval_episodes=1", "--results", str(results), "--no-progress"])
    err = capsys.readouterr().err
    assert code == 2 and "training diverged: loss" in err
    folder = results / "runs" / "bc" / "Pendulum-v1" / "seed0"
    status = json.loads((folder / "status.json").read_text())
    assert status["status"] == "diverged" and status["progress"] == 200
    assert torch.load(folder / "checkpoint.pt", weights_only=True)["counters"]["progress"] == 200
