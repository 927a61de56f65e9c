"""A watchdog that takes a process's descendants down with it, even when it is SIGKILLed.

A local Ray instance started by `irlbench sweep --backend ray` runs as the driver's child processes
(GCS, raylet, workers), which a SIGKILL of the driver would leave running. `start(pid)` spawns a small
detached process that keeps a list of the driver's descendants (pid and start time, from /proc) and,
once the driver is gone, kills every one still alive. Linux only (/proc); elsewhere it does nothing.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

POLL_S = 0.5


def _stat(pid: int) -> tuple[int, str] | None:
    """(parent pid, start time) of a live process, from /proc/<pid>/stat; None when it is gone."""
    try:
        text = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return None
    fields = text[text.rfind(")") + 2:].split()  # after the command name, which may hold spaces
    return (int(fields[1]), fields[19]) if fields[0] not in ("Z", "X") else None


def descendants(pid: int) -> dict[int, str]:
    """Every live descendant of `pid`: pid -> start time (which tells a reused pid from the process seen)."""
    children: dict[int, list[int]] = {}
    starts: dict[int, str] = {}
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            st = _stat(int(entry.name))
            if st is not None:
                children.setdefault(st[0], []).append(int(entry.name))
                starts[int(entry.name)] = st[1]
    out, stack = {}, list(children.get(pid, []))
    while stack:
        p = stack.pop()
        if p not in out and p in starts:
            out[p] = starts[p]
            stack.extend(children.get(p, []))
    return out


def watch(pid: int) -> None:
    """Poll until `pid` is gone, then SIGKILL the descendants it had (and theirs)."""
    me = os.getpid()
    seen: dict[int, str] = {}
    while _stat(pid) is not None:
        seen.update(descendants(pid))
        time.sleep(POLL_S)
    for p in list(seen):
        seen.update(descendants(p))
    for p, start in seen.items():
        st = _stat(p)
        if p != me and st is not None and st[1] == start:
            try:
                os.kill(p, signal.SIGKILL)
            except OSError:
                pass


def start(pid: int | None = None) -> subprocess.Popen | None:
    """Spawn the watchdog for `pid` (default: this process); returns it (stop it with .kill()), or None off Linux."""
    if not Path("/proc/self/stat").exists():
        return None
    return subprocess.Popen([sys.executable, "-m", "irlbench.suite.reaper", str(pid or os.getpid())],
                            stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                            start_new_session=True)


if __name__ == "__main__":
    watch(int(sys.argv[1]))
