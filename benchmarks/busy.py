"""Run a command on a busy machine: CPU hogs on every core beside it.

    python benchmarks/busy.py [--hogs N] -- make test

Starts ``N`` processes (default: one per core) that spin in a pure-Python
loop at the same priority as the command, runs the command, samples the load
average every 10 s while it runs, stops the hogs and prints one line: the
command's exit status, its wall time and the load averages seen. Exits with
the command's status. This is how the suite is shown to pass on a machine
doing something else (a researcher's laptop); it is not a benchmark and
times nothing but the one command.
"""

from __future__ import annotations

import argparse
import multiprocessing as mp
import os
import subprocess
import sys
import threading
import time


def _spin() -> None:
    x = 0
    while True:
        x = (x * 1103515245 + 12345) & 0xFFFFFFFF


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--hogs", type=int, default=os.cpu_count() or 1,
                    help="busy processes beside the command (default: one per core)")
    ap.add_argument("command", nargs=argparse.REMAINDER, help="the command, after --")
    a = ap.parse_args(argv)
    cmd = a.command[1:] if a.command[:1] == ["--"] else a.command
    if not cmd:
        ap.error("pass the command after --, e.g. python benchmarks/busy.py -- make test")
    if a.hogs < 0:
        ap.error(f"--hogs must be >= 0, got {a.hogs}")
    hogs = [mp.Process(target=_spin, daemon=True) for _ in range(a.hogs)]
    for h in hogs:
        h.start()
    loads: list[float] = []
    done = threading.Event()

    def sample() -> None:
        while not done.wait(10.0):
            loads.append(os.getloadavg()[0])

    threading.Thread(target=sample, daemon=True).start()
    t0 = time.monotonic()
    try:
        rc = subprocess.call(cmd)
    finally:
        done.set()
        for h in hogs:
            h.terminate()
        for h in hogs:
            h.join()
    took = time.monotonic() - t0
    pids = " ".join(str(h.pid) for h in hogs) or "none"
    seen = f"load average (1 min) {min(loads):.1f}-{max(loads):.1f}, median {sorted(loads)[len(loads) // 2]:.1f}" \
        if loads else "no load sample"
    print(f"busy.py: {' '.join(cmd)} exited {rc} after {took:.0f} s with {a.hogs} hogs on {os.cpu_count()} cores; "
          f"{seen}; hogs stopped (pids {pids})", flush=True)
    return rc


if __name__ == "__main__":
    sys.exit(main())
