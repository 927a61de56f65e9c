"""Process-wide settings every irlbench process (CLI, sweep worker, bench) starts with."""

from __future__ import annotations

import ctypes
import os
import platform
import sys
from contextlib import contextmanager

import torch

# glibc mallopt parameters (malloc.h)
_M_TRIM_THRESHOLD, _M_TOP_PAD, _M_MMAP_THRESHOLD = -1, -2, -3


def tune_allocator() -> bool:
    """Keep freed memory in the heap instead of handing it back to the kernel at every free.

    A SAC update frees and re-allocates a few dozen activation buffers of 100-500 KB. glibc's
    defaults serve those from fresh mmaps or trim the heap top when they are freed, so the next
    update page-faults its way back in: measured here, 460-840 minor faults per batch-256 update and
    ~15% of its time. With a 32 MB mmap threshold (glibc's 64-bit maximum; the replay buffer is still
    mmapped) and a 1 GB trim threshold the update runs fault-free. Returns False where the C library is
    not glibc (nothing changed).
    """
    if not sys.platform.startswith("linux"):
        return False
    try:
        libc = ctypes.CDLL("libc.so.6")
        mallopt = libc.mallopt
    except (OSError, AttributeError):
        return False
    return bool(mallopt(_M_MMAP_THRESHOLD, 32 << 20) and mallopt(_M_TRIM_THRESHOLD, 1 << 30)
                and mallopt(_M_TOP_PAD, 16 << 20))


BF16_CPU_FLAGS = ("avx512_bf16", "amx_bf16")  # x86 instructions that compute bf16 products natively


def cpu_has_native_bf16(cpuinfo: str | None = None) -> bool | None:
    """Whether this CPU multiplies bf16 natively (True/False on Linux x86, from /proc/cpuinfo's flags; None
    where it cannot tell). Without it torch emulates bf16 matrix products: measured on an AVX2-only EPYC,
    0.6 GFLOP/s against fp32's 9.1 for 256x256 products, so sac.precision=bf16 is ~6x slower there."""
    if cpuinfo is None:
        try:
            cpuinfo = open("/proc/cpuinfo").read()
        except OSError:
            return None
    flags = next((line.split(":", 1)[1].split() for line in cpuinfo.splitlines() if line.startswith("flags")), None)
    if flags is None:
        return None
    return any(flag in flags for flag in BF16_CPU_FLAGS)


def cpu_model(cpuinfo: str | None = None) -> str:
    """The CPU's model name (/proc/cpuinfo), else the platform's machine type: what measured speeds are
    stamped with, so an estimate can tell it is read on another machine."""
    if cpuinfo is None:
        try:
            cpuinfo = open("/proc/cpuinfo").read()
        except OSError:
            cpuinfo = ""
    name = next((line.split(":", 1)[1].strip() for line in cpuinfo.splitlines() if line.startswith("model name")), "")
    return name or platform.processor() or platform.machine()


_warned_bf16 = False


def warn_if_bf16_is_emulated(precision: str) -> None:
    """One stderr line per process when bf16 was asked for on a CPU that emulates it."""
    global _warned_bf16
    if precision == "bf16" and not _warned_bf16 and cpu_has_native_bf16() is False:
        _warned_bf16 = True
        print(f"irlbench: sac.precision=bf16 on a CPU without {' or '.join(BF16_CPU_FLAGS)}: bf16 products are "
              "emulated here, several times slower than fp32 (sac.precision=fp32 is the faster choice)",
              file=sys.stderr)


def configure_process(threads: int | None = None) -> None:
    """One torch/OpenMP thread per process (on 2 cores, 2 threads collapse under contention; override
    with IRLBENCH_THREADS) and the allocator tuning above."""
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    os.environ.setdefault("MKL_NUM_THREADS", "1")

    torch.set_num_threads(threads or int(os.environ.get("IRLBENCH_THREADS", "1")))
    tune_allocator()


@contextmanager
def denormals_flushed():
    """Flush-to-zero for the SAC update (this thread's FP mode, restored after).

    A trained agent's update meets denormal numbers (below 1.2e-38: the gradients of nearly dead
    units, squared in Adam's second moment), each an assist costing ~100 cycles on this CPU; measured
    here after 2,000 Hopper steps, the same update took 7.3 ms without and 5.7 ms with flushing at batch
    256 (5.1 vs 3.0 ms at batch 100), a fresh agent alike in both. Only the update is flushed: MuJoCo's
    physics (and so every recorded trajectory) runs in the default mode.
    """
    flushed = torch.set_flush_denormal(True)
    try:
        yield
    finally:
        if flushed:
            torch.set_flush_denormal(False)
