"""Atomic writes under a simulated crash, appended rows, run-folder locks across processes, sweeps."""

import subprocess
import sys

import pytest

from irlbench.common.errors import UserError
from irlbench.common.files import atomic_write, locked, write_text
from irlbench.run.folder import append_row, read_rows


def test_atomic_write_keeps_the_old_file_when_the_writer_crashes(tmp_path):
    path = tmp_path / "config.yaml"
    write_text(path, "old: 1\n")

    def crash(f):
        f.write("new: half")
        raise RuntimeError("killed mid-write")

    with pytest.raises(RuntimeError):
        atomic_write(path, crash)
    assert path.read_text() == "old: 1\n"
    assert [p.name for p in tmp_path.iterdir()] == ["config.yaml"]  # the temp file is gone too


def test_rows_survive_a_torn_last_line(tmp_path):
    path = tmp_path / "evals.csv"
    for i in range(3):
        append_row(path, ["a", "b"], {"a": i, "b": i * i})
    with open(path, "a") as f:
        f.write("3,")  # a crash in the middle of a line (no newline)
    assert read_rows(path) == [{"a": "0", "b": "0"}, {"a": "1", "b": "1"}, {"a": "2", "b": "4"}]


LOCKER = """
import sys, time
from irlbench.common.files import locked
with locked(__import__('pathlib').Path(sys.argv[1])):
    print('locked', flush=True)
    time.sleep(30)
"""


def test_two_processes_cannot_run_one_folder(tmp_path):
    holder = subprocess.Popen([sys.executable, "-c", LOCKER, str(tmp_path / "run")], stdout=subprocess.PIPE, text=True)
    try:
        assert holder.stdout.readline().strip() == "locked"
        with pytest.raises(UserError, match="in use by another process"):
            with locked(tmp_path / "run"):
                pass
    finally:
        holder.kill()
        holder.wait()
    with locked(tmp_path / "run"):  # released when its holder dies
        pass


def test_parallel_sweep_workers_lose_no_row(tmp_path, monkeypatch):
    import irlbench.suite.specs as specs
    import irlbench.suite.sweep as sweep

    (tmp_path / "par.yaml").write_text(
        "algos: [bc]\ntasks: [Pendulum-v1]\nseeds: [0, 1, 2, 3]\nsteps: {bc: 100}\n"
        "overrides: {bc: {updates_per_iteration: 50, run: {eval_every: 50, eval_episodes: 1}}}\n")
    monkeypatch.setattr(specs, "TABLES_DIR", tmp_path)
    results = tmp_path / "results"
    outcome = sweep.run_suite(specs.load_suite("par"), results, workers=2)
    assert sorted(status for _, status in outcome) == ["ok"] * 4
    for seed in range(4):
        rows = read_rows(results / "par" / "bc" / "Pendulum-v1" / f"seed{seed}" / "evals.csv")
        assert [int(r["updates"]) for r in rows] == [0, 50, 100]
    again = sweep.run_suite(specs.load_suite("par"), results, workers=2)  # finished runs are skipped
    assert sorted(status for _, status in again) == ["ok"] * 4


def test_options_added_later_leave_older_run_configs_resumable():
    from irlbench.common.config import same_config

    stored = {"run": {"eval_every": 5}, "task_spec": {"expert": {"algo": "ppo"}}}
    assert same_config(stored, {"run": {"eval_every": 5, "keep_best": False},
                                "task_spec": {"expert": {"algo": "ppo", "warm_start": None}}})
    assert not same_config(stored, {"run": {"eval_every": 5, "keep_best": True}, "task_spec": {"expert": {"algo": "ppo"}}})
    assert not same_config(stored, {"run": {"eval_every": 6}, "task_spec": {"expert": {"algo": "ppo"}}})
    assert not same_config(stored, {"run": {}, "task_spec": {"expert": {"algo": "ppo"}}})  # a key gone


@pytest.mark.parametrize("failure", ["enospc", "torch-zip-writer"])
def test_a_full_disk_is_said_as_such_and_the_previous_file_stays(tmp_path, monkeypatch, failure):
    """Issue 53: a full disk during a write (a checkpoint) says so in one line, keeps the file before it and leaves
    no temp file. torch's zip writer says only 'unexpected pos ...', so a failure while the disk has no space left
    counts too."""
    import errno
    import shutil

    from irlbench.common.errors import UserError
    from irlbench.common.files import atomic_write

    path = tmp_path / "checkpoint.pt"
    path.write_bytes(b"the previous checkpoint")

    def write(f):
        f.write(b"half of it")
        if failure == "enospc":
            raise OSError(errno.ENOSPC, "No space left on device")
        raise RuntimeError("[enforce fail at inline_container.cc:664] . unexpected pos 282752 vs 282644")

    if failure == "torch-zip-writer":
        usage = shutil.disk_usage(tmp_path)
        monkeypatch.setattr(shutil, "disk_usage", lambda p: usage._replace(free=4096))
    with pytest.raises(UserError, match="no space left on the disk of .* while writing checkpoint.pt; the previous "
                                         "checkpoint.pt is intact; free space and run the same command to resume"):
        atomic_write(path, write, binary=True)
    assert path.read_bytes() == b"the previous checkpoint"
    assert [p.name for p in tmp_path.iterdir()] == ["checkpoint.pt"]


def test_another_write_error_is_not_called_a_full_disk(tmp_path):
    from irlbench.common.files import atomic_write

    def write(f):
        raise RuntimeError("boom")

    with pytest.raises(RuntimeError, match="boom"):
        atomic_write(tmp_path / "x.json", write)
