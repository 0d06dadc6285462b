"""Benchmark: rattle maps on 1 and 2 workers, and how their cost grows with the points.

Prints, from one run on this machine, for the book's second driveline
(``data/examples/two_gear_pairs.toml``, both gear pairs unsmoothed, the exact
solver; 25 engine speeds per row of the map):
  * points per second of a map of 4 rows and of 8 rows in this process (one
    worker), and the ratio of their costs per point (linear growth: ~1);
  * points per second of the 8-row map on a local pool of 2 processes and
    on a Dask ``LocalCluster`` of 2 workers (the start of the pool or
    cluster and the workers' first kernel load excluded: one pool or cluster
    serves many maps);
  * the speed-up S on 2 workers and the serial fraction f it implies by
    Amdahl's law (S = 1 / (f + (1 - f) / 2), so f = 2 / S - 1).
The three maps of 8 rows must agree to the last digit.

Run: .venv/bin/python benchmarks/bench_map.py
"""

from __future__ import annotations

import numpy as np

from driveline import parallel
from driveline.rattle import rattle_map
from driveline.studies.maps import SECOND_FILE
from driveline.systemfile import load_assembly

SPEEDS = np.linspace(600.0, 1800.0, 25)


def one_map(assembly, rows: int, **kw):
    m = rattle_map(assembly, speed_rpm=SPEEDS, amplitude=np.linspace(25.0, 200.0, rows),
                   element="idle", method="exact", **kw)
    assert m.success, m.frame.loc[~m.frame["success"], "message"].tolist()
    return m


def best(assembly, rows: int, repeat: int = 2, **kw):
    """The faster of ``repeat`` runs (the machine is shared: the minimum is the least disturbed)."""
    return min((one_map(assembly, rows, **kw) for _ in range(repeat)), key=lambda m: m.elapsed)


def main() -> None:
    a = load_assembly(SECOND_FILE)
    one_map(a, 1, workers=1)  # compile the kernels
    small = best(a, 4, workers=1)
    big = best(a, 8, workers=1)
    with parallel.local_executor(2) as ex:
        one_map(a, 2, executor=ex)  # the workers load their kernels
        pool = best(a, 8, executor=ex)
    with parallel.dask_executor(n_workers=2) as ex:
        one_map(a, 2, executor=ex)
        dask = best(a, 8, executor=ex)
    for other in (pool, dask):
        assert other.frame.drop(columns="message").equals(big.frame.drop(columns="message"))
    rate = {k: len(m.frame) / m.elapsed for k, m in
            (("small", small), ("big", big), ("pool", pool), ("dask", dask))}
    print("map of the two gear pairs (exact solver), 25 speeds per row; the faster of 2 runs each")
    print(f"1 worker,  4 rows ({len(small.frame):3d} points): {small.elapsed:6.2f} s   {rate['small']:6.1f} points/s")
    print(f"1 worker,  8 rows ({len(big.frame):3d} points): {big.elapsed:6.2f} s   {rate['big']:6.1f} points/s")
    print(f"cost per point, 8 rows / 4 rows: {rate['small'] / rate['big']:.2f}   (linear growth: ~1)")
    for k, label in (("pool", "2 workers, process pool"), ("dask", "2 workers, Dask LocalCluster")):
        s = rate[k] / rate["big"]
        print(f"{label:29s} ({len(big.frame):3d} points): {len(big.frame) / rate[k]:6.2f} s   "
              f"{rate[k]:6.1f} points/s   speed-up {s:.2f} x   serial fraction {2.0 / s - 1.0:+.2f}")
    print("(a serial fraction below 0 is the noise of a shared machine; the 8 rows split 4 + 4)")
    print("the 8-row maps of 1 worker, the pool and Dask are identical")


if __name__ == "__main__":
    main()
