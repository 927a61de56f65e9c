"""One failed run never stops a sweep; a killed sweep leaves no Ray processes; resumes leave no repeated
log lines and no temp files."""

import json
import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest
from hypothesis import given
from hypothesis import strategies as st

from irlbench.cli import main
from irlbench.common.files import locked

SUITE = """\
algos: [bc, dagger]
tasks: [Pendulum-v1]
seeds: [0, 1, 2]
steps: {bc: 20, dagger: 20}
overrides:
  bc: {updates_per_iteration: 10, run: {eval_every: 10, eval_episodes: 1}}
  # a bound no loss stays under: these runs diverge by the finite-divergence rule
  dagger: {round_steps: 10, bc_updates: 10, run: {eval_every: 10, eval_episodes: 1, divergence_bound: 1.0e-9,
           divergence_patience: 1}}
"""


def test_a_crash_a_divergence_and_a_held_run_do_not_stop_the_sweep(tmp_path, monkeypatch, capsys):
    import irlbench.suite.specs as specs
    from irlbench.algorithms.bc import BC

    (tmp_path / "tables").mkdir()
    (tmp_path / "tables" / "mixed.yaml").write_text(SUITE)
    monkeypatch.setattr(specs, "TABLES_DIR", tmp_path / "tables")
    original = BC.train_iteration

    def crash_on_seed_2(self, max_steps):
        if self.ctx.seed == 2:
            raise RuntimeError("boom in the loss")
        return original(self, max_steps)

    monkeypatch.setattr(BC, "train_iteration", crash_on_seed_2)
    results = tmp_path / "results"
    held = results / "mixed" / "bc" / "Pendulum-v1" / "seed0"
    with locked(held):  # another process is running bc seed 0
        code = main(["sweep", "--workers", "1", "--suite", "mixed", "--results", str(results)])
    captured = capsys.readouterr()
    assert code == 2  # failures without --keep-going
    assert "suite mixed: 1 runs complete, 3 diverged, 1 failed, 1 skipped" in captured.out, captured.out
    assert "bc Pendulum-v1 seed 2: failed: RuntimeError: boom in the loss" in captured.err
    assert "bc Pendulum-v1 seed 0: skipped (running elsewhere)" in captured.err
    run = lambda algo, seed: results / "mixed" / algo / "Pendulum-v1" / f"seed{seed}"
    assert json.loads((run("bc", 1) / "status.json").read_text())["status"] == "complete"
    crashed = json.loads((run("bc", 2) / "status.json").read_text())
    assert crashed["status"] == "failed" and crashed["reason"] == "RuntimeError: boom in the loss"
    for seed in range(3):
        status = json.loads((run("dagger", seed) / "status.json").read_text())
        assert status["status"] == "diverged" and "run.divergence_bound" in status["reason"]
    # once the lock is free, --wait collects the held run; --keep-going exits 0 despite the failures
    monkeypatch.setattr(BC, "train_iteration", original)
    assert main(["sweep", "--workers", "1", "--suite", "mixed", "--results", str(results), "--keep-going", "--wait"]) == 0
    assert json.loads((run("bc", 0) / "status.json").read_text())["status"] == "complete"
    assert json.loads((run("bc", 2) / "status.json").read_text())["status"] == "complete"  # resumed, fixed
    # the table names the diverged runs and counts them at the random level
    assert main(["table", "mixed", "--results", str(results), "--out", str(tmp_path / "t")]) == 0
    table = (tmp_path / "t.md").read_text()
    assert "3 diverged, counted at 0 normalised" in table


DRIVER = textwrap.dedent("""
    import subprocess, sys, time
    from irlbench.suite import reaper
    reaper.start()
    child = subprocess.Popen([sys.executable, "-c",
        "import subprocess, sys, time; subprocess.Popen(['sleep', '300']); time.sleep(300)"])
    time.sleep(1.5)
    print(child.pid, flush=True)
    time.sleep(300)
""")


def test_the_reaper_takes_a_killed_drivers_processes_down(tmp_path):
    from irlbench.suite.reaper import descendants

    driver = subprocess.Popen([sys.executable, "-c", DRIVER], stdout=subprocess.PIPE, text=True)
    child = int(driver.stdout.readline())
    tree = descendants(driver.pid)
    assert child in tree and len(tree) >= 3  # the reaper, the child and its sleeping grandchild
    time.sleep(1.0)  # the reaper has seen the tree
    driver.send_signal(signal.SIGKILL)
    driver.wait()
    deadline = time.time() + 10
    alive = lambda: [p for p in tree if os.path.exists(f"/proc/{p}") and
                     open(f"/proc/{p}/stat").read().split(") ")[1][0] not in "ZX"]
    while alive() and time.time() < deadline:
        time.sleep(0.2)
    assert not alive(), f"left running: {alive()}"


def test_ray_sweep_killed_leaves_no_ray_processes(tmp_path):
    pytest.importorskip("ray", reason="the Ray backend is an optional extra")
    suite = tmp_path / "tables"
    suite.mkdir()
    script = textwrap.dedent(f"""
        import irlbench.suite.specs as specs
        import irlbench.suite.sweep as sweep
        from pathlib import Path
        specs.TABLES_DIR = Path({str(suite)!r})
        (specs.TABLES_DIR / "slow.yaml").write_text("algos: [sac]\\ntasks: [Pendulum-v1]\\nseeds: [0]\\nsteps: {{sac: 100000}}\\n")
        s = specs.load_suite("slow")
        sweep.run_suite(s, Path({str(tmp_path / 'results')!r}), workers=1, backend="ray")
    """)
    driver = subprocess.Popen([sys.executable, "-c", script], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    from irlbench.suite.reaper import descendants

    deadline, tree = time.time() + 300, {}  # Ray's start takes >120 s on a loaded 2-core machine
    while time.time() < deadline:  # wait until the Ray worker runs the SAC run
        tree = {**tree, **descendants(driver.pid)}
        names = [open(f"/proc/{p}/cmdline").read() for p in descendants(driver.pid) if os.path.exists(f"/proc/{p}")]
        # the run goes on in a scratch folder of the Ray worker (no shared storage): its task's process title
        # names the task; the driver's results folder fills only when the task returns
        if any("raylet" in n for n in names) and any("_run_shipped" in n for n in names):
            break
        time.sleep(0.5)
    else:
        driver.kill()
        pytest.fail("the Ray sweep did not start in 300 s")
    time.sleep(2.0)
    tree = {**tree, **descendants(driver.pid)}
    driver.send_signal(signal.SIGKILL)
    driver.wait()
    deadline = time.time() + 20

    def alive():
        out = []
        for p, start in tree.items():
            try:
                fields = open(f"/proc/{p}/stat").read().rsplit(") ", 1)[1].split()
            except OSError:
                continue
            if fields[0] not in "ZX" and fields[19] == start:
                out.append(p)
        return out

    while alive() and time.time() < deadline:
        time.sleep(0.5)
    assert not alive(), f"Ray processes left running: {alive()}"


def _toy_runs():
    from irlbench.suite.specs import RunSpec

    return [RunSpec(a, t, s, 100, {}) for t in ("Pendulum-v1", "Hopper-v4") for a in ("bc", "gail") for s in (0, 1)]


@given(st.lists(st.integers(0, 7), unique=True, max_size=8))
def test_only_patterns_of_whole_runs_select_exactly_those_runs_in_that_order(picks):
    from irlbench.suite.specs import select_runs

    runs = _toy_runs()
    patterns = [f"{runs[i].algo}:{runs[i].task}:{runs[i].seed}" for i in picks]
    assert select_runs(runs, patterns) == ([runs[i] for i in picks] if picks else runs)


def test_only_patterns_with_wildcards_queue_each_run_once_and_refuse_what_the_suite_lacks():
    from irlbench.common.errors import UserError
    from irlbench.suite.specs import select_runs

    runs = _toy_runs()
    chosen = select_runs(runs, ["gail:Hopper-v4:1", "gail", "*:*:0"])
    assert [(r.algo, r.task, r.seed) for r in chosen] == [
        ("gail", "Hopper-v4", 1), ("gail", "Pendulum-v1", 0), ("gail", "Pendulum-v1", 1), ("gail", "Hopper-v4", 0),
        ("bc", "Pendulum-v1", 0), ("bc", "Hopper-v4", 0)]
    with pytest.raises(UserError, match=r"--only 'gial' names no run of this suite; its algorithms: bc, gail"):
        select_runs(runs, ["gial"])
    with pytest.raises(UserError, match="expected ALGO, ALGO:TASK or ALGO:TASK:SEED"):
        select_runs(runs, ["gail::1"])


def test_a_shipped_run_resumes_from_the_drivers_files_in_a_folder_of_its_own(tmp_path, interrupt):
    """The Ray backend's task needs no shared storage: handed the driver's files of an interrupted run, it resumes
    in a scratch folder of its own, and the files it returns, written into a second results folder, hold the
    uninterrupted run's rows and logs."""
    from irlbench.run.folder import RunFolder, read_rows
    from irlbench.run.trainer import run_experiment
    from irlbench.suite.specs import RunSpec
    from irlbench.suite.sweep import _run_shipped, folder_files, store_folder_files

    over = {"sac": {"learning_starts": 50, "batch_size": 16, "hidden_sizes": [16, 16]},
            "run": {"chunk": 100, "eval_every": 200, "eval_episodes": 1, "checkpoint_every": 100}}
    ref, _ = run_experiment("gail", "Pendulum-v1", 0, over, 600, "s", tmp_path / "ref", progress=False)
    interrupt("gail", "Pendulum-v1", over, 600, "s", tmp_path / "driver", at=4)
    driver = RunFolder.of(tmp_path / "driver", "s", "gail", "Pendulum-v1", 0)
    sent = folder_files(driver)
    assert "checkpoint.pt" in sent and not any(n.startswith(".") for n in sent)
    spec = RunSpec(algo="gail", task="Pendulum-v1", seed=0, overrides=over, steps=600)
    _, outcome, returned = _run_shipped(spec, "s", sent)
    assert outcome == "ok"
    collected = RunFolder.of(tmp_path / "collected", "s", "gail", "Pendulum-v1", 0)
    store_folder_files(collected, returned)
    strip = lambda rows: [{k: v for k, v in r.items() if k != "wall_s"} for r in rows]
    assert strip(read_rows(collected.path / "evals.csv")) == strip(read_rows(ref / "evals.csv"))
    status = lambda folder: {k: v for k, v in json.loads((folder / "status.json").read_text()).items() if k != "wall_s"}
    assert status(collected.path)["status"] == "complete" and status(collected.path) == status(ref)
    with pytest.raises(Exception, match="no run-folder file"):
        store_folder_files(collected, {"../escape": b""})


@pytest.mark.slow
def test_a_ray_sweep_on_a_multi_node_cluster_loses_nothing_when_a_node_dies(tmp_path, monkeypatch):
    """A real multi-node Ray cluster made as a user makes one: `ray start --head` (no CPUs) and two
    `ray start --address` nodes, each started in a working folder of its own; one node is killed mid-sweep.
    Every run completes, in the driver's results folder, with the rows of a local sweep; no task runs after the
    sweep returns and no process of the cluster is left once it is stopped."""
    pytest.importorskip("ray", reason="the Ray backend is an optional extra")
    import shutil
    import socket
    import tempfile
    import threading

    import irlbench.suite.specs as specs
    import irlbench.suite.sweep as sweep
    from irlbench.run.folder import read_rows

    (tmp_path / "four.yaml").write_text(
        "algos: [gail]\ntasks: [Pendulum-v1]\nseeds: [0, 1, 2, 3]\nsteps: {gail: 400}\n"
        "overrides: {gail: {sac: {learning_starts: 50, batch_size: 16, hidden_sizes: [16, 16]},\n"
        "                   run: {chunk: 100, eval_every: 100, eval_episodes: 1}}}\n")
    monkeypatch.setattr(specs, "TABLES_DIR", tmp_path)
    suite = specs.load_suite("four")
    sweep.run_suite(suite, tmp_path / "local", workers=1)
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        port = sock.getsockname()[1]
    ray_cli = str(Path(sys.executable).with_name("ray"))
    # the nodes' temp root a folder of this test's: `ray start --head` leaves ray_current_cluster there, not in
    # /tmp/ray (where a later ray.init() on this machine would try to join the stopped cluster); short, as Ray's
    # socket paths must fit 107 bytes
    ray_tmp = tempfile.mkdtemp(prefix="irlray", dir="/tmp")
    env = {**os.environ, "PYTHONPATH": str(Path(__file__).resolve().parent.parent), "RAY_TMPDIR": ray_tmp}

    def node(name: str, *args: str) -> subprocess.Popen:
        (tmp_path / name).mkdir()
        return subprocess.Popen([ray_cli, "start", "--block", *args], cwd=tmp_path / name, env=env,
                                start_new_session=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)

    address, started = f"127.0.0.1:{port}", time.time()
    nodes = [node("head", "--head", f"--port={port}", "--num-cpus=0", "--include-dashboard=false")]
    try:
        _wait_for_nodes(address, 1, env)
        for count, name in enumerate(("node-a", "node-b"), start=2):  # one at a time: two joining at once race
            nodes.append(node(name, f"--address={address}", "--num-cpus=1"))
            _wait_for_nodes(address, count, env)
        monkeypatch.setenv("RAY_ADDRESS", address)
        killed: list[float] = []

        def kill_when_running():  # once runs are being collected: node a dies under whatever it runs
            deadline = time.time() + 180
            while not list((tmp_path / "ray").glob("four/gail/Pendulum-v1/seed*/evals.csv")) and time.time() < deadline:
                time.sleep(0.2)
            os.killpg(nodes[1].pid, signal.SIGKILL)
            killed.append(time.time())

        killer = threading.Thread(target=kill_when_running)
        killer.start()
        outcome = sweep.run_suite(suite, tmp_path / "ray", workers=2, backend="ray")
        finished = time.time()
        killer.join()
        assert killed and killed[0] < finished  # the node died while the sweep ran
        assert sorted(status for _, status in outcome) == ["ok"] * 4
        for seed in range(4):
            got, want = (read_rows(tmp_path / root / "four" / "gail" / "Pendulum-v1" / f"seed{seed}" / "evals.csv")
                         for root in ("ray", "local"))
            assert [{k: v for k, v in r.items() if k != "wall_s"} for r in got] == \
                   [{k: v for k, v in r.items() if k != "wall_s"} for r in want]
        sessions = {n.pid for n in nodes}
        assert _session_processes(sessions, "raylet"), "no raylet seen in the nodes' sessions: the checks see nothing"
        assert not _session_processes(sessions, "_run_shipped"), "a run task still runs after the sweep returned"
    finally:
        for n in nodes:
            if n.poll() is None:
                os.killpg(n.pid, signal.SIGTERM)
                n.wait(timeout=60)
        shutil.rmtree(ray_tmp, ignore_errors=True)
    deadline = time.time() + 30
    while _session_processes({n.pid for n in nodes}) and time.time() < deadline:
        time.sleep(0.5)
    assert not _session_processes({n.pid for n in nodes}), "left running after the cluster was stopped"
    assert not Path("/tmp/ray/ray_current_cluster").exists() or \
        Path("/tmp/ray/ray_current_cluster").stat().st_mtime < started, "the test left this machine a cluster address"


def _wait_for_nodes(address: str, count: int, env: dict, timeout: float = 240) -> None:
    """Until the cluster at `address` has `count` live nodes (a loaded 2-core machine takes a minute)."""
    script = (f"import ray; ray.init(address={address!r}, log_to_driver=False); "
              "print(sum(n['Alive'] for n in ray.nodes()))")
    deadline = time.time() + timeout
    while time.time() < deadline:
        out = subprocess.run([sys.executable, "-c", script], env=env, capture_output=True, text=True)
        if out.returncode == 0 and out.stdout.strip().splitlines()[-1:] == [str(count)]:
            return
        time.sleep(2)
    pytest.fail(f"the Ray cluster at {address} did not reach {count} nodes in {timeout:.0f} s")


def _session_processes(sessions: set[int], fragment: str = "") -> list[tuple[int, str]]:
    """Live processes of the given sessions (each `ray start` node was started as a session of its own, and its
    raylet and workers stay in it) whose command line holds `fragment`."""
    found = []
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            fields = (entry / "stat").read_text().rsplit(") ", 1)[1].split()
            cmdline = (entry / "cmdline").read_text().replace("\0", " ")
        except OSError:
            continue
        if fields[0] not in "ZX" and int(fields[3]) in sessions and fragment in cmdline:
            found.append((int(entry.name), cmdline[:120]))
    return found
