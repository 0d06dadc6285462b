"""Benchmark: the solvers' compiled kernels from an empty numba cache, once before the processes that use them.

A fresh checkout has no numba cache, so the first process to reach a kernel compiles it; every
other process that reaches it before the cache file is written compiles it again. A book build
starts its compute step's workers and its first notebooks together, so several processes compiled
the same kernels side by side. :func:`driveline.prefetch.compile_kernels` (which the book build runs
first) compiles them once, one process per part.

Prints, from one run on this machine, each in a new, empty numba cache folder (``NUMBA_CACHE_DIR``):
  * the baseline: one process that runs the same solves as the warm-up's parts one after the
    other, compiling every kernel (what each of the processes that start together paid);
  * ``compile_kernels()``: its parts side by side, and the ratio of its wall time to the baseline's;
  * the same with the cache it wrote (only loading), and that ratio;
  * the package's compiled kernels (``@njit(cache=True)``) that the warm-up left uncompiled: each is
    compiled again by every process that reaches it first (target: none).
Run: .venv/bin/python benchmarks/bench_compile.py
"""

from __future__ import annotations

import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import driveline
from driveline.prefetch import KERNEL_PARTS, _loaded_kernels

SERIAL = ("from driveline.prefetch import _compile_part; "
          + "; ".join(f"_compile_part({p!r})" for p in KERNEL_PARTS))
WARM = "from driveline.prefetch import compile_kernels; compile_kernels()"


def timed(code: str, cache: Path) -> float:
    env = dict(os.environ, NUMBA_CACHE_DIR=str(cache))
    t = time.perf_counter()
    subprocess.run([sys.executable, "-c", code], env=env, check=True)
    return time.perf_counter() - t


def kernels() -> list[str]:
    """``file.function`` (numba's name of its cache files) of every ``@njit(cache=True)`` function of the package."""
    import importlib
    import pkgutil

    for m in pkgutil.walk_packages(driveline.__path__, "driveline."):
        if not m.name.endswith("__main__"):
            importlib.import_module(m.name)
    return sorted({f"{k.__module__.rsplit('.', 1)[-1]}.{k.py_func.__qualname__}" for k in _loaded_kernels()})


def main() -> None:
    with tempfile.TemporaryDirectory() as a, tempfile.TemporaryDirectory() as b:
        t_serial = timed(SERIAL, Path(a))
        t_cold = timed(WARM, Path(b))
        t_warm = timed(WARM, Path(b))
        # numba names each index file <module>.<function>-<line>.py<ver>.nbi
        cached = {f.name.split("-")[0] for f in Path(b).rglob("*.nbi")}
    missing = [k for k in kernels() if k not in cached]
    print(f"baseline, one process compiling every part in turn: {t_serial:7.1f} s")
    print(f"compile_kernels(), {len(KERNEL_PARTS)} parts side by side:       {t_cold:7.1f} s   "
          f"ratio to the baseline {t_cold / t_serial:.2f}")
    print(f"compile_kernels() again (loading the cache):    {t_warm:7.1f} s   ratio {t_warm / t_serial:.2f}")
    print(f"kernels left uncompiled by the warm-up: {len(missing)}" + (f" ({', '.join(missing)})" if missing else ""))


if __name__ == "__main__":
    main()
