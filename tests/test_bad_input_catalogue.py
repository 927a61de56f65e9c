"""The bad-input catalogue: every malformed input gets one line naming the problem, exit code 2,
no traceback, and nothing written to the results folder."""

import pickle

import numpy as np
import pytest

from irlbench.cli import main
from irlbench.run.folder import RunFolder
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


def flipped_bytes(tmp_path):
    raw = bytearray(good_bytes(tmp_path))
    middle = len(raw) // 2
    raw[middle:middle + 16] = bytes(b ^ 0xFF for b in raw[middle:middle + 16])
    return bytes(raw)


def forged_shape(tmp_path):
    """A demo file whose observations member claims (1e12, 3) float32 in a 100-byte member."""
    import io
    import zipfile

    path = tmp_path / "forged.npz"
    with zipfile.ZipFile(path, "w") as zf:
        header = io.BytesIO()
        np.lib.format.write_array_header_1_0(header, {"descr": "<f4", "fortran_order": False, "shape": (10 ** 12, 3)})
        zf.writestr("observations.npy", np.lib.format.MAGIC_PREFIX + bytes([1, 0]) + header.getvalue()[8:] + b"\0" * 100)
    return path.read_bytes()


def meta_file(tmp_path, name, meta_json: str):
    path = tmp_path / f"{name}.npz"
    demos = make_demos()
    arrays = {k: getattr(demos, k) for k in ("observations", "actions", "rewards", "terminations", "truncations",
                                             "episode_lengths")}
    np.savez(path, **arrays, meta_json=np.array(meta_json))
    return path


TEXT_RETURN = '{"task": "Pendulum-v1", "expert_return_mean": "lots"}'
CATALOGUE = [
    ("flipped-bytes", lambda t: RUN + ["--set", f"run.demos={demo_file(t, 'x', raw=flipped_bytes(t))}"], "corrupt"),
    ("forged-member-shape", lambda t: RUN + ["--set", f"run.demos={demo_file(t, 'y', raw=forged_shape(t))}"], "claims shape (1000000000000, 3)"),
    ("meta-nested-deep", lambda t: RUN + ["--set", f"run.demos={meta_file(t, 'm', '[' * 200_000 + ']' * 200_000)}"], "nests too deep to read"),
    ("meta-expert-return-text", lambda t: RUN + ["--set", "run.demos=" + str(meta_file(t, "e", TEXT_RETURN))], "metadata expert_return_mean must be a number, got str 'lots'"),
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
    import irlbench.suite.specs as specs

    (tmp_path / "broken.yaml").write_text("algos: [bc\ntasks: x\n")
    monkeypatch.setattr(specs, "TABLES_DIR", tmp_path)
    assert main(["sweep", "--workers", "1", "--suite", "broken"]) == 2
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


# -- values that reach torch or numpy: every algorithm's own fields, by the rule its name falls under --------
def _field_cases() -> list[tuple[str, list[str], str]]:
    """Bad values for each registered online/offline algorithm's fields, derived from its Config: a rate
    that is NaN, infinite, zero or negative; a size or count of zero; a negative layer width; an unknown
    activation. Each must fail where the config is resolved, before anything is written."""
    import dataclasses

    from irlbench.common.config import _is_positive_count, _is_rate
    from irlbench.core import registry

    cases = []
    for algo in registry.algorithm_names(include_tabular=False):
        fields = {f.name: f for f in dataclasses.fields(registry.load_algorithm_class(algo).Config)}
        base = ["run", "--algo", algo, "--env", "Pendulum-v1", "--steps", "10"]
        rates = [n for n in fields if _is_rate(n)][:2]
        counts = [n for n in fields if _is_positive_count(n)][:2]
        widths = [n for n in fields if n.endswith("hidden_sizes")][:1]
        activations = [n for n in fields if n.endswith("activation")][:1]
        for name in rates:
            cases.append((f"{algo}-{name}-nan", base + ["--set", f"{name}=.nan"], f"{algo}.{name} must be a finite number"))
            cases.append((f"{algo}-{name}-negative", base + ["--set", f"{name}=-1e-3"], f"{algo}.{name} must be > 0"))
        if rates:
            cases.append((f"{algo}-{rates[0]}-inf", base + ["--set", f"{rates[0]}=.inf"], "must be a finite number"))
            cases.append((f"{algo}-{rates[0]}-zero", base + ["--set", f"{rates[0]}=0"], f"{algo}.{rates[0]} must be > 0"))
        for name in counts:
            cases.append((f"{algo}-{name}-zero", base + ["--set", f"{name}=0"], f"{algo}.{name} must be > 0"))
        for name in widths:
            cases.append((f"{algo}-{name}-negative", base + ["--set", f"{name}=[-5]"], "must be a positive layer width"))
            cases.append((f"{algo}-{name}-zero", base + ["--set", f"{name}=[0, 64]"], "must be a positive layer width"))
        for name in activations:
            cases.append((f"{algo}-{name}-typo", base + ["--set", f"{name}=relux"], "(did you mean 'relu'?)"))
        # legal but absurd (issue 53, kind 1): each would crash after the run folder, hang, or ask for memory
        if rates:
            cases.append((f"{algo}-{rates[0]}-1e308", base + ["--set", f"{rates[0]}=1e308"], "is above the limit 10.0"))
        if counts:
            cases.append((f"{algo}-{counts[0]}-1e12", base + ["--set", f"{counts[0]}=1e12"], "is above the limit"))
        if widths:
            cases.append((f"{algo}-{widths[0]}-65536x2", base + ["--set", f"{widths[0]}=[65536, 65536]"],
                          "this machine can hold"))
        if "agent_trajs" in fields:
            cases.append((f"{algo}-agent_trajs-memory", base + ["--set", "agent_trajs=1e8"], "GiB are free"))
    return cases


GAIL = ["run", "--algo", "gail", "--env", "Pendulum-v1", "--steps", "10"]
SHARED_BLOCK_CASES = [
    ("sac-scalar", GAIL + ["--set", "sac=3"], "sac must be a mapping of sac settings"),
    ("run-scalar", RUN + ["--set", "run=3"], "run must be a mapping of run settings"),
    ("sac-lr-nan", GAIL + ["--set", "sac.lr=nan"], "sac.lr must be a finite number"),
    ("sac-lr-negative", GAIL + ["--set", "sac.lr=-1e-3"], "sac.lr must be > 0"),
    ("sac-lr-inf", GAIL + ["--set", "sac.lr=.inf"], "sac.lr must be a finite number"),
    ("sac-hidden-negative", GAIL + ["--set", "sac.hidden_sizes=[-8]"], "sac.hidden_sizes[0] must be a positive"),
    ("sac-hidden-huge", GAIL + ["--set", "sac.hidden_sizes=[10000000]"], "is above the limit"),
    ("sac-buffer-huge", GAIL + ["--set", "sac.buffer_size=1e13"], "sac.buffer_size = 10,000,000,000,000 is above"),
    ("sac-batch-huge", GAIL + ["--set", "sac.batch_size=1e12"], "sac.batch_size = 1,000,000,000,000 is above"),
    ("sac-batch-zero", GAIL + ["--set", "sac.batch_size=0"], "sac.batch_size must be > 0"),
    ("sac-activation", GAIL + ["--set", "sac.activation=relux"], "sac.activation must be one of"),
    ("sac-gamma", GAIL + ["--set", "sac.gamma=2"], "sac.gamma and sac.tau must lie in (0, 1]"),
    ("sac-tau-zero", GAIL + ["--set", "sac.tau=0"], "sac.gamma and sac.tau must lie in (0, 1]"),
    ("sac-alpha-negative", GAIL + ["--set", "sac.alpha=-0.1"], "sac.alpha must be >= 0"),
    ("sac-alpha-lr-nan", GAIL + ["--set", "sac.alpha_lr=nan"], "sac.alpha_lr must be a finite number"),
    ("sac-actor-lr-zero", GAIL + ["--set", "sac.actor_lr=0"], "sac.actor_lr must be > 0"),
    ("sac-update-every-zero", GAIL + ["--set", "sac.update_every=0"], "sac.update_every must be > 0"),
    ("sac-gradient-steps-zero", GAIL + ["--set", "sac.gradient_steps=0"], "sac.gradient_steps must be > 0"),
    ("sac-learning-starts-negative", GAIL + ["--set", "sac.learning_starts=-1"], "sac.learning_starts must be >= 0"),
    ("sac-precision", GAIL + ["--set", "sac.precision=fp8"], "sac.precision 'fp8' is not one of"),
    ("sac-n-critics-zero", GAIL + ["--set", "sac.n_critics=0"], "sac.n_critics must be > 0"),
    ("run-eval-episodes-zero", RUN + ["--set", "run.eval_episodes=0"], "run.eval_episodes must be > 0"),
    ("run-trajs-zero", RUN + ["--set", "run.n_expert_trajs=0"], "run.n_expert_trajs must be > 0"),
    ("run-checkpoint-zero", RUN + ["--set", "run.checkpoint_every=0"], "run.checkpoint_every must be > 0"),
    ("run-divergence-bound", RUN + ["--set", "run.divergence_bound=-1"], "run.divergence_bound must be > 0"),
    ("run-divergence-nan", RUN + ["--set", "run.divergence_bound=nan"], "run.divergence_bound must be a finite"),
    ("run-total-steps-text", RUN[:-2] + ["--set", "run.total_steps=many"], "run.total_steps must be an integer"),
    ("steps-disagree", RUN + ["--set", "run.total_steps=20"], "--steps 10 and run.total_steps=20 disagree"),
    ("run-demos-number", RUN + ["--set", "run.demos=3"], "run.demos must be a string"),
    ("seed-negative", RUN + ["--seed", "-1"], "--seed must be an integer in [0, 4294967295], got -1"),
    ("seed-huge", RUN + ["--seed", "99999999999"], "--seed must be an integer in [0, 4294967295]"),
    ("tabular-on-continuous", ["run", "--algo", "maxent_irl", "--env", "Pendulum-v1"], "maxent_irl is a tabular method"),
    ("tabular-trro-on-hopper", ["run", "--algo", "trro", "--env", "Hopper-v4"], "trro is a tabular method"),
    ("bc-lr-zero", RUN + ["--set", "lr=0"], "bc.lr must be > 0"),
    ("bc-hidden-zero", RUN + ["--set", "hidden_sizes=[0, 64]"], "bc.hidden_sizes[0] must be a positive layer width"),
    ("bc-l2-weight-negative", RUN + ["--set", "l2_weight=-1"], "bc.l2_weight must be >= 0"),
    ("ml-irl-policy-steps-zero", ["run", "--algo", "ml_irl", "--env", "Pendulum-v1", "--set", "policy_steps=0"], "ml_irl.policy_steps must be > 0"),
    ("piro-agent-trajs-zero", ["run", "--algo", "piro", "--env", "Pendulum-v1", "--set", "agent_trajs=0"], "piro.agent_trajs must be > 0"),
    ("piro-reward-clamp-negative", ["run", "--algo", "piro", "--env", "Pendulum-v1", "--set", "reward_clamp=-1"], "piro.reward_clamp must be >= 0"),
    ("filter-reset-prob", ["run", "--algo", "filter", "--env", "Pendulum-v1", "--set", "reset_prob=1.5"], "filter.reset_prob must lie in [0, 1]"),
    ("dagger-beta-decay", ["run", "--algo", "dagger", "--env", "Pendulum-v1", "--set", "beta_decay=-0.5"], "dagger.beta_decay must lie in [0, 1]"),
    ("run-suite-outside", RUN + ["--suite", "../../outside"], "suite name '../../outside' must be"),
    ("run-suite-absolute", RUN + ["--suite", "/tmp/x"], "suite name '/tmp/x' must be"),
    ("demos-minari-empty", RUN + ["--set", "run.demos=minari:"], "minari: needs a dataset id"),
    ("demos-minari-unknown-says-how", RUN + ["--set", "run.demos=minari:nobody/nothing-v0"], "minari download nobody/nothing-v0"),
]


def _write(path, text: str) -> str:
    path.write_text(text)
    return str(path)


def demos_dir(t):
    (t / "folder").mkdir()
    return t / "folder"


def meta_not_object(t):
    path = demo_file(t, "m")
    with np.load(path) as z:
        arrays = dict(z)
    arrays["meta_json"] = np.array("[1, 2]")
    np.savez(path, **arrays)
    return path


DEMO_CASES = [
    ("demos-a-directory", lambda t: RUN + ["--set", f"run.demos={demos_dir(t)}"], "is a directory, not a file"),
    ("demos-meta-not-object", lambda t: RUN + ["--set", f"run.demos={meta_not_object(t)}"], "meta_json) must be a JSON object"),
]


@pytest.mark.parametrize("name,argv,fragment", _field_cases() + SHARED_BLOCK_CASES, ids=lambda v: v if isinstance(v, str) and " " not in v else None)
def test_bad_values_are_caught_where_the_config_resolves(name, argv, fragment, tmp_path, capsys):
    results = tmp_path / "results"
    code = main(list(argv) + ["--results", str(results)])
    err = capsys.readouterr().err
    assert code == 2, err
    assert err.startswith("irlbench: error: ") and fragment in err, err
    assert err.count("\n") == 1 and "Traceback" not in err
    assert not results.exists()


@pytest.mark.parametrize("name,argv,fragment", DEMO_CASES, ids=[c[0] for c in DEMO_CASES])
def test_bad_demo_sources(name, argv, fragment, tmp_path, capsys):
    test_catalogue(name, argv, fragment, tmp_path, capsys)


# -- other commands: nothing trains, nothing is written -----------------------------------------------------
def _suite_file(t, text):
    (t / "tables").mkdir(exist_ok=True)
    (t / "tables" / "mine.yaml").write_text(text)
    return ["sweep", "--suite", "mine", "--dry-run"]


SUITE_OK = "algos: [bc, gail]\ntasks: [Pendulum-v1]\nseeds: [0]\n"


def alias_bomb(levels: int = 9) -> str:
    """A billion-laughs document: each level lists the one before ten times (10^9 values from ~600 bytes)."""
    lines = ['a0: &a0 ["lol"]'] + [f"a{i}: &a{i} [{', '.join([f'*a{i - 1}'] * 10)}]" for i in range(1, levels + 1)]
    return "\n".join(lines) + "\n"


def _write_bytes(path, raw: bytes) -> str:
    path.write_bytes(raw)
    return str(path)


YAML_CASES = [  # the settings files irlbench reads: a run's --config and a suite, each damaged the same ways
    ("alias-bomb", lambda: alias_bomb(), "expands to more than 100,000 values"),
    ("deep-nesting", lambda: "default: " + "[" * 60 + "]" * 60 + "\n", "nests deeper than 50 levels"),
    ("parser-recursion", lambda: "default: " + "[" * 20000 + "]" * 20000 + "\n", "nests too deep to parse"),
    ("utf16", lambda: "default: {lr: 1.0e-3}\n".encode("utf-16"), "is UTF-16 encoded; save it as UTF-8"),
    ("latin1", lambda: "# caf\xe9\ndefault: {lr: 1.0e-3}\n".encode("latin-1"), "is not UTF-8 text"),
]


def _yaml_file(t, name, content):
    raw = content() if callable(content) else content
    return _write_bytes(t / name, raw if isinstance(raw, bytes) else raw.encode())


COMMAND_CASES = [
    *((f"run-config-{n}", lambda t, c=c: RUN + ["--config", _yaml_file(t, "bc.yaml", c)], f) for n, c, f in YAML_CASES),
    *((f"suite-file-{n}", lambda t, c=c: ["sweep", "--suite", _yaml_file(t, "mine.yaml", c), "--dry-run"], f)
      for n, c, f in YAML_CASES),
    ("set-alias-bomb", lambda t: RUN + ["--set", "hidden_sizes=[&a [1,1,1,1,1,1,1,1,1,1], " + ", ".join(["*a"] * 10) + "]",
                                        "--set", "lr=" + "[" * 60 + "]" * 60], "nests deeper than 50 levels"),
    ("suite-name-trailing-newline", lambda t: ["sweep", "--suite", "demo\n", "--dry-run"], "suite name 'demo\\n' must be"),
    ("report-out-a-folder", lambda t: ["report", "--suite", "demo", "--out", str(t)], "is a folder; name the HTML file"),
    ("lr-overflows-float32", lambda t: RUN + ["--set", "lr=1e308"], "bc.lr = 1e+308 is above the limit 10.0"),
    ("total-steps-forever", lambda t: RUN[:-2] + ["--set", "run.total_steps=1e308"], "above the limit 1,000,000,000"),
    ("eval-episodes-huge", lambda t: RUN + ["--set", "run.eval_episodes=100000000"], "run.eval_episodes = 100,000,000 is above the limit 10,000"),
    ("hidden-sizes-17gb", lambda t: RUN + ["--set", "hidden_sizes=[65536, 65536]"], "holds 4,294,967,296 weights between its hidden layers"),
    ("sweep-seeds-huge", lambda t: ["sweep", "--suite", "demo", "--seeds", "100000000", "--dry-run"], "--seeds must be a positive integer up to 10,000"),
    ("report-bootstrap-huge", lambda t: ["report", "--suite", "demo", "--bootstrap-reps", "1000000000"], "--bootstrap-reps must be a positive integer up to 100,000"),
    ("suite-20k-seeds", lambda t: _suite_file(t, "algos: [bc]\ntasks: [Pendulum-v1]\nseeds: [" + ", ".join(map(str, range(20_000))) + "]\n"), "lists 20,000 seeds, above the limit 10,000"),
    ("expert-n-demos-negative", lambda t: ["expert", "--env", "Pendulum-v1", "--n-demos", "-1", "--out", str(t / "o")], "--n-demos must be a positive integer, got -1"),
    ("expert-n-demos-zero", lambda t: ["expert", "--env", "Pendulum-v1", "--n-demos", "0", "--out", str(t / "o")], "--n-demos must be a positive integer, got 0"),
    ("expert-steps-zero", lambda t: ["expert", "--env", "Pendulum-v1", "--steps", "0", "--out", str(t / "o")], "--steps must be a positive integer"),
    ("expert-seed-negative", lambda t: ["expert", "--env", "Pendulum-v1", "--seed", "-3", "--out", str(t / "o")], "--seed must be an integer in"),
    ("bench-speed-steps-zero", lambda t: ["bench", "--speed", "--tasks", "Pendulum-v1", "--steps", "0"], "--steps must be a positive integer, got 0"),
    ("bench-steps-negative", lambda t: ["bench", "--steps", "-5"], "--steps must be a positive integer"),
    ("bench-unknown-task", lambda t: ["bench", "--speed", "--tasks", "Pendulm-v1"], "unknown task 'Pendulm-v1' (did you mean 'Pendulum-v1'?)"),
    ("transfer-from-nothing", lambda t: ["transfer", "--from", str(t / "nope"), "--env", "PendulumHeavy-v1", "--results", str(t / "results")], "not a run folder"),
    ("transfer-episodes-zero", lambda t: ["transfer", "--from", str(t), "--env", "PendulumHeavy-v1", "--episodes", "0"], "--episodes must be a positive integer"),
    ("transfer-steps-zero", lambda t: ["transfer", "--from", str(t), "--env", "PendulumHeavy-v1", "--steps", "0"], "--steps must be a positive integer"),
    ("transfer-suite-outside", lambda t: ["transfer", "--from", str(t), "--env", "PendulumHeavy-v1", "--suite", "../up"], "suite name '../up' must be"),
    ("sweep-suite-file-absent", lambda t: ["sweep", "--suite", "../../outside"], "suite file ../../outside does not exist"),
    ("sweep-suite-file-bad-stem", lambda t: ["sweep", "--suite", _write(t / "my suite.yaml", "algos: [bc]\ntasks: [Pendulum-v1]\n")], "suite name 'my suite' must be"),
    ("sweep-suite-file-unknown-algo", lambda t: ["sweep", "--suite", _write(t / "mine.yaml", "algos: [gial]\ntasks: [Pendulum-v1]\n"), "--dry-run"], "unknown algorithm 'gial'"),
    ("sweep-suite-file-paper-absent", lambda t: ["sweep", "--suite", _write(t / "mine.yaml", "algos: [bc]\ntasks: [Pendulum-v1]\npaper: nope.csv\n"), "--dry-run"], "cannot read the paper's numbers"),
    ("sweep-suite-file-paper-no-task", lambda t: ["sweep", "--suite", _write(t / "mine.yaml", "algos: [bc]\ntasks: [Pendulum-v1]\npaper: p.csv\n"), "--dry-run"] if _write(t / "p.csv", "a,b\n1,2\n") else [], "need a 'task' column"),
    ("run-config-absent", lambda t: RUN + ["--config", str(t / "absent.yaml")], "cannot read config"),
    ("run-config-unknown-key", lambda t: RUN + ["--config", _write(t / "bc.yaml", "default: {learning_rate: 1}\n")], "unknown config key bc.learning_rate"),
    ("run-config-unknown-block", lambda t: RUN + ["--config", _write(t / "bc.yaml", "Pendulum-v9: {lr: 1.0e-3}\n")], "block 'Pendulum-v9' is neither 'default' nor a task"),
    ("run-config-block-not-mapping", lambda t: RUN + ["--config", _write(t / "bc.yaml", "default: 3\n")], "block 'default' must be a mapping of bc's settings"),
    ("run-config-bad-value", lambda t: RUN + ["--config", _write(t / "bc.yaml", "default: {lr: 0}\n")], "bc.lr must be > 0"),
    ("run-config-yaml-syntax", lambda t: RUN + ["--config", _write(t / "bc.yaml", "default: {lr: [\n")], "YAML syntax error in"),
    ("sweep-suite-typo", lambda t: ["sweep", "--suite", "tabel1"], "unknown suite 'tabel1' (did you mean 'table1'?)"),
    ("sweep-zero-seeds", lambda t: ["sweep", "--suite", "demo", "--seeds", "0", "--dry-run"], "--seeds must be a positive integer"),
    ("sweep-unknown-scale", lambda t: ["sweep", "--suite", "table1", "--scale", "huge", "--dry-run"], "has no scale 'huge'"),
    ("suite-override-bad-value", lambda t: _suite_file(t, SUITE_OK + "overrides: {bc: {lr: -3}}\n"), "suite[mine].overrides.bc: bc.lr must be > 0"),
    ("suite-override-unknown-key", lambda t: _suite_file(t, SUITE_OK + "overrides: {bc: {learning_rate: 3}}\n"), "unknown config key bc.learning_rate"),
    ("suite-override-unknown-algo", lambda t: _suite_file(t, SUITE_OK + "overrides: {gial: {lr: 3}}\n"), "'gial' is not an algorithm of the suite"),
    ("suite-override-not-mapping", lambda t: _suite_file(t, SUITE_OK + "overrides: {bc: 3}\n"), "overrides.bc must be a mapping of settings"),
    ("suite-overrides-list", lambda t: _suite_file(t, SUITE_OK + "overrides: [1]\n"), "overrides must map an algorithm (or 'default') to its settings"),
    ("suite-steps-zero", lambda t: _suite_file(t, SUITE_OK + "steps: {bc: 0}\n"), "suite[mine].steps.bc must be a positive integer budget"),
    ("suite-steps-text", lambda t: _suite_file(t, SUITE_OK + "steps: {default: lots}\n"), "steps.default must be a positive integer budget"),
    ("suite-steps-unknown-algo", lambda t: _suite_file(t, SUITE_OK + "steps: {gail2: 10}\n"), "'gail2' is not an algorithm of the suite"),
    ("suite-unused-scale-typo", lambda t: _suite_file(t, SUITE_OK + "scales: {smoke: {taks: [Pendulum-v1]}}\n"), "unknown config key suite[mine].scales.smoke.taks"),
    ("suite-unused-scale-steps", lambda t: _suite_file(t, SUITE_OK + "scales: {smoke: {steps: {bc: -1}}}\n"), "scales.smoke.steps.bc must be a positive integer"),
    ("suite-unused-scale-task", lambda t: _suite_file(t, SUITE_OK + "scales: {smoke: {tasks: [Hoper-v4]}}\n"), "unknown task 'Hoper-v4'"),
    ("suite-unknown-algo", lambda t: _suite_file(t, "algos: [bc, gial]\ntasks: [Pendulum-v1]\n"), "unknown algorithm 'gial'"),
    ("suite-unknown-task", lambda t: _suite_file(t, "algos: [bc]\ntasks: [Pendulum-v9]\n"), "unknown task 'Pendulum-v9'"),
    ("suite-algos-word", lambda t: _suite_file(t, "algos: everything\ntasks: [Pendulum-v1]\n"), "algos must be a list of algorithms or 'all'"),
    ("suite-unknown-key", lambda t: _suite_file(t, SUITE_OK + "budget: 3\n"), "unknown config key suite[mine].budget"),
    ("suite-python-tag", lambda t: _suite_file(t, "algos: !!python/object/apply:os.system ['true']\ntasks: [Pendulum-v1]\n"), "YAML syntax error"),
    ("plot-unknown-suite", lambda t: ["plot", "curves", "--suite", "nosuch", "--results", str(t / "results")], "'nosuch' is neither a suite"),
    ("plot-suite-outside", lambda t: ["plot", "curves", "--suite", "../x", "--results", str(t / "results")], "suite file ../x does not exist"),
    ("plot-suite-bad-name", lambda t: ["plot", "curves", "--suite", "a b", "--results", str(t / "results")], "suite name 'a b' must be"),
    ("plot-grid-nothing", lambda t: ["plot", "grid", "--suite", "nosuch", "--results", str(t / "results")], "no recovered rewards"),
    ("table-unknown-suite", lambda t: ["table", "nosuch"], "unknown suite 'nosuch'"),
    ("table-no-results", lambda t: ["table", "demo", "--results", str(t / "results"), "--out", str(t / "out")], "no results under"),
    ("pin-unknown-algo", lambda t: ["pin", "--update", "--only", "gial"], "pin --only: unknown algorithm(s) gial"),
]


@pytest.mark.parametrize("name,argv,fragment", COMMAND_CASES, ids=[c[0] for c in COMMAND_CASES])
def test_other_commands(name, argv, fragment, tmp_path, monkeypatch, capsys):
    import irlbench.suite.specs as specs
    from irlbench.common.files import REPO_ROOT

    if name.startswith("suite-"):
        monkeypatch.setattr(specs, "TABLES_DIR", tmp_path / "tables")
    tracked = {p: p.read_bytes() for p in (REPO_ROOT / "tables").glob("*.yaml")}
    args = argv(tmp_path)
    before = {p for p in tmp_path.rglob("*")}
    code = main(args)
    err = capsys.readouterr().err
    assert code == 2, err
    assert err.startswith("irlbench: error: ") and fragment in err, err
    assert err.count("\n") == 1 and "Traceback" not in err
    assert {p for p in tmp_path.rglob("*")} == before  # nothing written
    assert all(p.read_bytes() == b for p, b in tracked.items())  # no tracked file touched


# -- damaged files in a finished run folder ---------------------------------------------------------------
@pytest.fixture(scope="module")
def finished_bc(tmp_path_factory):
    """R: a finished bc run folder."""
    results = tmp_path_factory.mktemp("finished") / "results"
    assert main(["run", "--algo", "bc", "--env", "Pendulum-v1", "--steps", "10", "--set", "run.eval_episodes=1",
                 "--results", str(results), "--no-progress"]) == 0
    return results


def _damage(name, data):
    def apply(folder):
        (folder / name).write_bytes(data) if isinstance(data, bytes) else (folder / name).write_text(data)
    return apply


def _empty_evals(folder):
    rows = (folder / "evals.csv").read_text().splitlines()
    (folder / "evals.csv").write_text(rows[0] + "\n")


def _pickle_checkpoint(folder):
    class Payload:
        def __reduce__(self):
            return (open, (str(folder / "PWNED"), "w"))

    import torch

    torch.save({"algorithm": Payload()}, folder / "checkpoint.pt")


FOLDER_CASES = [
    ("status-truncated", _damage("status.json", '{"status": "compl'), "run", "status.json: damaged status file"),
    ("status-not-object", _damage("status.json", "[1, 2]"), "run", "status.json: not a run status"),
    ("status-no-status", _damage("status.json", '{"progress": 3}'), "run", "status.json: not a run status"),
    ("status-binary", _damage("status.json", b"\xff\xfe\x00junk"), "run", "status.json: damaged status file"),
    ("config-broken-yaml", _damage("config.yaml", "algo: bc\n  task: [Pendulum\n"), "run", "config.yaml: damaged run config"),
    ("config-not-mapping", _damage("config.yaml", "- 1\n- 2\n"), "run", "config.yaml: not an irlbench run config"),
    ("config-python-tag", _damage("config.yaml", "algo: !!python/object/apply:os.system ['true']\n"), "run", "config.yaml: damaged run config"),
    ("evals-empty-but-complete", _empty_evals, "run", "marked complete but has no evaluation rows"),
    ("status-truncated-in-table", _damage("status.json", '{"sta'), "table", "status.json: damaged status file"),
    ("evals-garbage-in-table", _damage("evals.csv", "a,b\n1,2\n"), "table", "evals.csv: not an irlbench evals.csv"),
    ("evals-bad-number-in-table", None, "table", "evals.csv: row 1 is damaged"),
    ("evals-bad-episodes-in-table", None, "table", "evals.csv: row 1 is damaged (n_episodes='ten')"),
    ("evals-garbage-in-plot", _damage("evals.csv", "\x00\x01garbage\n"), "plot", "evals.csv: not an irlbench evals.csv"),
    ("checkpoint-truncated-transfer", _damage("checkpoint.pt", b"PK\x03\x04trunc"), "transfer", "checkpoint.pt: unreadable or foreign checkpoint"),
    ("checkpoint-pickle-transfer", _pickle_checkpoint, "transfer", "checkpoint.pt: unreadable or foreign checkpoint"),
    ("config-broken-transfer", _damage("config.yaml", "algo: [\n"), "transfer", "config.yaml: damaged run config"),
    ("checkpoint-truncated-resume", None, "resume", "checkpoint.pt: unreadable checkpoint"),
    ("checkpoint-string-counters-resume", None, "resume", "checkpoint.pt: damaged counters (progress='10'"),
]


def _string_counters(folder):
    import torch

    state = torch.load(folder / "checkpoint.pt", weights_only=True)
    state["counters"]["progress"] = str(state["counters"]["progress"])
    torch.save(state, folder / "checkpoint.pt")


def _bad_number(folder, column: int = 7, value: str = "lots"):
    lines = (folder / "evals.csv").read_text().splitlines()
    cells = lines[1].split(",")
    cells[column] = value  # return_mean by default
    (folder / "evals.csv").write_text("\n".join([lines[0], ",".join(cells), *lines[2:]]) + "\n")


@pytest.mark.parametrize("name,damage,command,fragment", FOLDER_CASES, ids=[c[0] for c in FOLDER_CASES])
def test_damaged_run_folder(name, damage, command, fragment, finished_bc, tmp_path, monkeypatch, capsys):
    import shutil

    import irlbench.suite.specs as specs

    results = tmp_path / "results"
    shutil.copytree(finished_bc, results)
    folder = results / "runs" / "bc" / "Pendulum-v1" / "seed0"
    if name == "evals-bad-number-in-table":
        damage = _bad_number
    if name == "evals-bad-episodes-in-table":
        damage = lambda f: _bad_number(f, column=11, value="ten")  # noqa: E731 (n_episodes)
    if command == "resume":  # an unfinished run with a damaged checkpoint
        (folder / "status.json").write_text('{"status": "running"}')
        damage = _string_counters if name == "checkpoint-string-counters-resume" else \
            _damage("checkpoint.pt", b"PK\x03\x04trunc")
    damage(folder)
    (tmp_path / "tables").mkdir()
    (tmp_path / "tables" / "runs.yaml").write_text("algos: [bc]\ntasks: [Pendulum-v1]\nseeds: [0]\n")
    monkeypatch.setattr(specs, "TABLES_DIR", tmp_path / "tables")
    snapshot = {p: p.read_bytes() for p in folder.iterdir() if p.is_file() and p.name != ".lock"}
    argv = {"run": RUN + ["--set", "run.eval_episodes=1", "--results", str(results)],
            "resume": RUN + ["--set", "run.eval_episodes=1", "--results", str(results)],
            "table": ["table", "runs", "--results", str(results), "--out", str(tmp_path / "t")],
            "plot": ["plot", "curves", "--suite", "runs", "--results", str(results), "--out", str(tmp_path / "c")],
            "transfer": ["transfer", "--from", str(folder), "--env", "PendulumHeavy-v1", "--steps", "10",
                         "--results", str(tmp_path / "elsewhere")]}[command]
    code = main(argv + ["--no-progress"] if command in ("run", "resume", "transfer") else argv)
    err = capsys.readouterr().err
    assert code == 2, err
    assert err.startswith("irlbench: error: ") and fragment in err, err
    assert err.count("\n") == 1 and "Traceback" not in err
    assert not (folder / "PWNED").exists()
    after = {p: p.read_bytes() for p in folder.iterdir() if p.is_file() and p.name != ".lock"}
    if command != "resume":  # a resume that fails may record why in status.json; nothing else changes
        assert after == snapshot
    else:
        assert {p: b for p, b in after.items() if p.name != "status.json"} == \
               {p: b for p, b in snapshot.items() if p.name != "status.json"}
    assert not (tmp_path / "elsewhere").exists() and not (tmp_path / "t.md").exists()


# Every file of a run folder that a command reads, damaged every way a disk, a crash or an editor damages a
# file, derived from RunFolder's names (a file added there joins the catalogue): each is one line naming it.
FILE_DAMAGES = {"binary": b"\xff\xfe\x00\x81junk\x00", "utf16": "status: complete\n".encode("utf-16"),
                "folder": None, "empty": b""}
# (the bc run writes one of RunFolder.LOGS, metrics.jsonl; recovery.jsonl and visitation.jsonl are cut back on
# resume by the same reader, cut_jsonl)
READ_BY = {"resume": (RunFolder.STATUS, RunFolder.CONFIG, RunFolder.EVALS, RunFolder.CHECKPOINT, RunFolder.METRICS),
           "table": (RunFolder.STATUS, RunFolder.EVALS)}


def _file_damage_cases():
    cases = []
    for command, names in READ_BY.items():
        for name in names:
            for damage in FILE_DAMAGES:
                if damage == "empty" and name == RunFolder.METRICS:
                    continue  # an empty log is a log without lines yet (a resume recomputes them)
                cases.append((command, name, damage))
    return cases


@pytest.mark.parametrize("command,name,damage", _file_damage_cases(), ids=lambda v: str(v))
def test_every_run_file_damaged_every_way(command, name, damage, finished_bc, tmp_path, monkeypatch, capsys):
    import shutil

    import irlbench.suite.specs as specs

    results = tmp_path / "results"
    shutil.copytree(finished_bc, results)
    folder = results / "runs" / "bc" / "Pendulum-v1" / "seed0"
    if command == "resume":
        (folder / "status.json").write_text('{"status": "running"}')
    (folder / name).unlink()
    (folder / name).mkdir() if FILE_DAMAGES[damage] is None else (folder / name).write_bytes(FILE_DAMAGES[damage])
    (tmp_path / "tables").mkdir()
    (tmp_path / "tables" / "runs.yaml").write_text("algos: [bc]\ntasks: [Pendulum-v1]\nseeds: [0]\n")
    monkeypatch.setattr(specs, "TABLES_DIR", tmp_path / "tables")
    others = {p: p.read_bytes() for p in folder.iterdir() if p.is_file() and p.name not in (".lock", "status.json")}
    argv = {"resume": RUN + ["--set", "run.eval_episodes=1", "--results", str(results), "--no-progress"],
            "table": ["table", "runs", "--results", str(results), "--out", str(tmp_path / "t")]}[command]
    code = main(argv)
    err = capsys.readouterr().err
    assert code == 2, err
    assert err.startswith("irlbench: error: ") and f"{name}:" in err, err
    assert err.count("\n") == 1 and "Traceback" not in err
    assert {p: p.read_bytes() for p in others} == others  # nothing but the status's reason is written
    assert not (tmp_path / "t.md").exists()


def test_a_resume_refuses_an_evals_file_that_lost_rows(finished_bc, tmp_path, capsys):
    """Rows are fsynced before each checkpoint, so fewer rows than the checkpoint counts means lost results:
    resuming would write a table with a hole in it."""
    import shutil

    results = tmp_path / "results"
    shutil.copytree(finished_bc, results)
    folder = results / "runs" / "bc" / "Pendulum-v1" / "seed0"
    (folder / "status.json").write_text('{"status": "running"}')
    header = (folder / "evals.csv").read_text().splitlines()[0]
    (folder / "evals.csv").write_text(header + "\n")
    code = main(RUN + ["--set", "run.eval_episodes=1", "--results", str(results), "--no-progress"])
    err = capsys.readouterr().err
    assert code == 2 and "holds 0 evaluation rows, but the checkpoint was taken after" in err, err
    assert (folder / "evals.csv").read_text() == header + "\n"


def test_a_held_run_is_in_use_not_damaged(finished_bc, tmp_path, capsys):
    import shutil

    from irlbench.common.files import locked

    results = tmp_path / "results"
    shutil.copytree(finished_bc, results)
    with locked(results / "runs" / "bc" / "Pendulum-v1" / "seed0"):
        code = main(RUN + ["--set", "run.eval_episodes=1", "--results", str(results), "--no-progress"])
    err = capsys.readouterr().err
    assert code == 2 and "is in use by another process" in err and err.count("\n") == 1


def test_finite_divergence_is_flagged_with_its_reason(tmp_path, capsys):
    import json

    results = tmp_path / "results"
    code = main(RUN[:-1] + ["40", "--set", "updates_per_iteration=10", "--set", "run.divergence_bound=1e-6",
                            "--set", "run.eval_episodes=1", "--results", str(results), "--no-progress"])
    err = capsys.readouterr().err
    assert code == 2 and "above the bound 1e-06 (run.divergence_bound) for 3 iterations in a row" in err, err
    status = json.loads((results / "runs" / "bc" / "Pendulum-v1" / "seed0" / "status.json").read_text())
    assert status["status"] == "diverged" and "run.divergence_bound" in status["reason"] and status["progress"] == 20
    # a bound that is not crossed lets the run finish
    code = main(RUN[:-1] + ["40", "--set", "updates_per_iteration=10", "--set", "run.eval_episodes=1",
                            "--results", str(tmp_path / "ok"), "--no-progress"])
    assert code == 0


def test_bench_speed_never_rewrites_the_tracked_estimate_unless_asked(tmp_path, monkeypatch, capsys):
    import irlbench.suite.specs as specs

    tables = tmp_path / "tables"
    tables.mkdir()
    (tables / "measured_speed.yaml").write_text("env_steps_per_s: {Pendulum-v1: 100.0}\n")
    monkeypatch.setattr(specs, "TABLES_DIR", tables)
    monkeypatch.setattr("irlbench.common.files.REPO_ROOT", tmp_path)
    assert main(["bench", "--speed", "--tasks", "Pendulum-v1", "--steps", "20"]) == 0
    assert (tables / "measured_speed.yaml").read_text() == "env_steps_per_s: {Pendulum-v1: 100.0}\n"
    assert "Pendulum-v1" in (tmp_path / "results" / "bench" / "measured_speed.yaml").read_text()


def test_the_estimate_survives_a_zero_or_junk_speed(tmp_path, monkeypatch):
    import irlbench.suite.cost as cost
    import irlbench.suite.specs as specs

    (tmp_path / "measured_speed.yaml").write_text("env_steps_per_s: {Pendulum-v1: 0.0, InvertedPendulum-v4: fast}\n")
    monkeypatch.setattr(specs, "TABLES_DIR", tmp_path)
    runs = [specs.RunSpec("gail", "Pendulum-v1", 0, 1000, {}), specs.RunSpec("gail", "InvertedPendulum-v4", 0, 1000, {})]
    cost = cost.estimate(runs)
    assert cost["hours"] == 0.0 and cost["tasks_without_speed"] == ["InvertedPendulum-v4", "Pendulum-v1"]


def test_plot_into_an_unwritable_place(finished_bc, tmp_path, monkeypatch, capsys):
    import irlbench.suite.specs as specs

    (tmp_path / "tables").mkdir()
    (tmp_path / "tables" / "runs.yaml").write_text("algos: [bc]\ntasks: [Pendulum-v1]\nseeds: [0]\n")
    monkeypatch.setattr(specs, "TABLES_DIR", tmp_path / "tables")
    code = main(["plot", "curves", "--suite", "runs", "--results", str(finished_bc), "--out", "/proc/nope/x"])
    err = capsys.readouterr().err
    assert code == 2 and "cannot write to /proc/nope" in err and err.count("\n") == 1, err


def test_table_caption_without_a_highlight_names_no_gain(finished_bc, tmp_path, monkeypatch, capsys):
    import irlbench.suite.specs as specs

    (tmp_path / "tables").mkdir()
    (tmp_path / "tables" / "runs.yaml").write_text("algos: [bc]\ntasks: [Pendulum-v1]\nseeds: [0]\n")
    monkeypatch.setattr(specs, "TABLES_DIR", tmp_path / "tables")
    assert main(["table", "runs", "--results", str(finished_bc), "--out", str(tmp_path / "t")]) == 0
    caption = (tmp_path / "t.md").read_text().splitlines()[0]
    assert "Gain" not in caption and "None" not in caption


def test_the_native_build_name_follows_the_source(tmp_path, monkeypatch):
    """Checkouts of different versions share one build cache without rebuilding over each other."""
    from irlbench.sac import native

    name = native.build_name()
    other = tmp_path / "sac_native.cpp"
    other.write_bytes(native.SOURCE.read_bytes() + b"\n// another version\n")
    monkeypatch.setattr(native, "SOURCE", other)
    assert native.build_name() != name and native.build_name().startswith("irlbench_sac_native_")


@pytest.mark.parametrize("damage", ["versions-a-list", "demos-a-string", "meta-nested-deep", "config-binary",
                                    "config-a-folder"])
def test_a_report_stands_on_damaged_descriptions_of_a_run(damage, finished_bc, tmp_path, monkeypatch, capsys):
    """meta.json describes a run and config.yaml is shown in the report: a damaged field or file there is left out
    of the page (shown as unreadable), the run's results still report, and nothing is written into the folder."""
    import json
    import shutil

    import irlbench.suite.specs as specs

    results = tmp_path / "results"
    shutil.copytree(finished_bc, results)
    folder = results / "runs" / "bc" / "Pendulum-v1" / "seed0"
    meta = json.loads((folder / "meta.json").read_text())
    if damage == "versions-a-list":
        (folder / "meta.json").write_text(json.dumps({**meta, "versions": ["torch", "2.13"]}))
    elif damage == "demos-a-string":
        (folder / "meta.json").write_text(json.dumps({**meta, "demos": "all of them"}))
    elif damage == "meta-nested-deep":
        (folder / "meta.json").write_text("[" * 200_000 + "]" * 200_000)
    elif damage == "config-binary":
        (folder / "config.yaml").write_bytes(b"\xff\xfe\x00\x01binary")
    else:
        (folder / "config.yaml").unlink()
        (folder / "config.yaml").mkdir()
    (tmp_path / "tables").mkdir()
    (tmp_path / "tables" / "runs.yaml").write_text("algos: [bc]\ntasks: [Pendulum-v1]\nseeds: [0]\n")
    monkeypatch.setattr(specs, "TABLES_DIR", tmp_path / "tables")
    before = sorted(p.name for p in folder.iterdir())
    code = main(["report", "--suite", "runs", "--results", str(results), "--out", str(tmp_path / "r.html"),
                 "--bootstrap-reps", "50"])
    assert code == 0, capsys.readouterr().err
    page = (tmp_path / "r.html").read_text()
    assert "Pendulum-v1" in page and ("unreadable" in page) == damage.startswith("config-")
    assert sorted(p.name for p in folder.iterdir()) == before


class _Payload:
    def __reduce__(self):  # what a malicious checkpoint would run on a plain torch.load
        import os

        return (os.system, ("touch PWNED",))


@pytest.mark.parametrize("name, write, fragment", [
    ("pickle-payload", lambda p: p.write_bytes(pickle.dumps({"agent": _Payload()})), "unreadable expert-training checkpoint"),
    ("torn-zip", lambda p: p.write_bytes(b"PK\x03\x04torn"), "unreadable expert-training checkpoint"),
    ("missing-keys", lambda p: __import__("torch").save({"agent": {}}, p), "not an irlbench expert-training checkpoint (missing stepper"),
])
def test_a_damaged_expert_training_checkpoint_is_one_line(name, write, fragment, tmp_path, monkeypatch, capsys):
    """Issue 53: `irlbench expert --work W` resumes from W's checkpoint; a damaged one is refused in one line and
    nothing of it runs."""
    from irlbench.envs import get_task
    from irlbench.experts.training import work_dir_for

    monkeypatch.chdir(tmp_path)
    work = work_dir_for(get_task("Pendulum-v1"), 0, tmp_path / "work")
    work.mkdir(parents=True)
    write(work / "checkpoint.pt")
    code = main(["expert", "--env", "Pendulum-v1", "--steps", "200", "--work", str(tmp_path / "work"),
                 "--out", str(tmp_path / "out")])
    err = capsys.readouterr().err
    assert code == 2 and err.startswith("irlbench: error: ") and fragment in err, err
    assert err.count("\n") == 1 and "Traceback" not in err
    assert not (tmp_path / "PWNED").exists() and not (tmp_path / "out").exists()
