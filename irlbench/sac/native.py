"""The C++ layer loops of the SAC update (irlbench/sac/native.cpp), built once per machine.

Built with torch's extension builder (g++ and ninja) into ~/.cache/irlbench (or $IRLBENCH_CACHE) on first
use, about a minute; later processes load the built module in well under a second. Where it cannot be
built (no compiler) the update falls back to the same maths as Python tensor ops, with one warning.
`IRLBENCH_NATIVE=0` turns it off. The build is named after this CPU's instruction-set flags and the torch
version, so machines sharing a home folder (a Ray cluster) never load each other's builds.
"""

from __future__ import annotations

import fcntl
import functools
import hashlib
import os
import platform
import shutil
import sys
import warnings
from pathlib import Path

import torch
from torch.utils import cpp_extension

from irlbench.common.files import cache_dir

SOURCE = Path(__file__).with_name("native.cpp")


def enabled() -> bool:
    """Whether the C++ kernels may be used (IRLBENCH_NATIVE=0 turns them off)."""
    return os.environ.get("IRLBENCH_NATIVE", "1").strip().lower() not in ("0", "false", "no", "off")


def _cpu_flags() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("flags"):
                return line
    except OSError:
        pass

    return platform.processor() or platform.machine()


def build_name() -> str:
    """The kernels' build name: this CPU's flags, the torch version and the source's hash."""
    # the source's hash too: checkouts of different versions share one cache and keep a build each
    source = hashlib.sha1(SOURCE.read_bytes()).hexdigest()
    tag = hashlib.sha1(f"{_cpu_flags()}|{torch.__version__}|{source}".encode()).hexdigest()[:10]
    return f"irlbench_sac_native_{tag}"


def build_directory(name: str) -> Path:
    """Where a build lives: $IRLBENCH_CACHE or ~/.cache/irlbench, native/<name>."""
    return cache_dir("native", name)


def _put_ninja_on_path() -> None:
    """torch runs `ninja` from PATH; pip installs it beside this Python, which a venv not activated (make's
    `.venv/bin/python -m pytest`) leaves off PATH."""
    here = Path(sys.executable).parent
    if shutil.which("ninja") is None and (here / "ninja").exists():
        os.environ["PATH"] = f"{here}{os.pathsep}{os.environ.get('PATH', '')}"


@functools.cache
def kernels():
    """The compiled module, or None (disabled, or the build failed: one warning says why)."""
    if not enabled():
        return None

    _put_ninja_on_path()
    name = build_name()
    folder = build_directory(name)
    try:
        folder.mkdir(parents=True, exist_ok=True)
        # One builder at a time (sweep workers start together). An flock dies with its process, where
        # torch's own lock file would outlive a killed build and stall every later process, so that
        # file is cleared here, under the flock, where no other builder can hold it.
        with open(folder / "irlbench.lock", "w") as lock:
            fcntl.flock(lock, fcntl.LOCK_EX)
            (folder / "lock").unlink(missing_ok=True)
            if not any(folder.glob(f"{name}*.so")):
                print(f"irlbench: building the C++ SAC kernels into {folder} (once per machine, about a minute)",
                      file=sys.stderr, flush=True)
            return cpp_extension.load(name, sources=[str(SOURCE)], extra_cflags=["-O3", "-march=native"],
                                      build_directory=str(folder), verbose=False)
    except Exception as error:  # no compiler, no ninja, a failed build: the Python ops do the same maths
        first_line = str(error).strip().splitlines()[0] if str(error).strip() else type(error).__name__
        warnings.warn(f"irlbench: C++ SAC kernels unavailable ({first_line}); using Python tensor ops "
                      f"(same maths, slower). Set IRLBENCH_NATIVE=0 to silence.", stacklevel=2)
        return None
