"""Independent computations through any ``concurrent.futures.Executor``.

Sweeps of a procedure map, points of a rattle map, the frequencies of an NS
sweep started independently: each is a function of its own arguments, so it
can run in this process, on a local process pool, or on a cluster whose
client offers an executor (a Dask ``distributed.Client`` does, through
``client.get_executor()``). :func:`run` maps a module-level function over
argument tuples and returns the results in order, whichever executor runs
them.

The default number of local workers is the machine's cores
(``os.cpu_count()``), or ``$DRIVELINE_WORKERS`` when set (``1`` runs in this
process, with no pool).
"""

from __future__ import annotations

import os
from concurrent.futures import Executor, ProcessPoolExecutor
from contextlib import contextmanager
from typing import Any, Callable, Iterable, Iterator, Sequence

from . import _validate as _v

__all__ = ["workers", "local_executor", "dask_executor", "run"]


def workers() -> int:
    """Local workers: ``$DRIVELINE_WORKERS`` if set, else the number of cores."""
    env = os.environ.get("DRIVELINE_WORKERS")
    if env:
        try:
            n = int(env)
        except ValueError:
            _v.fail("DRIVELINE_WORKERS", "a positive integer", env)
        return _v.integer("DRIVELINE_WORKERS", n, 1)
    return max(1, os.cpu_count() or 1)


@contextmanager
def local_executor(max_workers: int | None = None) -> Iterator[Executor | None]:
    """A local process pool (None, meaning this process, for one worker)."""
    n = workers() if max_workers is None else _v.integer("max_workers", max_workers, 1)
    if n == 1:
        yield None
        return
    with ProcessPoolExecutor(n) as ex:
        yield ex


@contextmanager
def dask_executor(address: str | None = None, n_workers: int | None = None) -> Iterator[Executor]:
    """The executor of a Dask ``distributed`` cluster.

    Parameters
    ----------
    address : str, optional
        A scheduler's address (``"tcp://host:8786"``) to connect to; None
        starts a ``LocalCluster`` of ``n_workers`` single-threaded worker
        processes (default :func:`workers`) for the duration of the block.
    n_workers : int, optional
        Workers of the local cluster (ignored with an address).

    Yields
    ------
    concurrent.futures.Executor
        ``client.get_executor(pure=False)``: what :func:`run` takes. Not
        pure: Dask would otherwise hand back the stored result of an
        identical earlier call instead of computing it, as no other executor
        does (and a benchmark would time the lookup).
    """
    from dask.distributed import Client, LocalCluster

    if address is not None:
        if not isinstance(address, str) or "://" not in address:
            _v.fail("address", "a scheduler address such as 'tcp://127.0.0.1:8786'", address)
        with Client(address) as client:
            yield client.get_executor(pure=False)
        return
    n = workers() if n_workers is None else _v.integer("n_workers", n_workers, 1)
    with LocalCluster(n_workers=n, threads_per_worker=1, processes=True, dashboard_address=None) as cluster, \
            Client(cluster) as client:
        yield client.get_executor(pure=False)


def run(fn: Callable[..., Any], tasks: Sequence[tuple] | Iterable[tuple], executor: Executor | None = None,
        progress: Callable[[int, int], None] | None = None, cost: Sequence[float] | None = None,
        on_result: Callable[[int, Any], None] | None = None) -> list[Any]:
    """``[fn(*t) for t in tasks]``, through ``executor`` when one is given.

    Parameters
    ----------
    fn : callable
        A module-level function (it is sent to the workers by reference).
    tasks : sequence of tuples
        The arguments of each call.
    executor : concurrent.futures.Executor, optional
        Anything with ``submit`` (a process pool, a Dask client's executor);
        default: this process, in order.
    progress : callable, optional
        Called with (done, total) after each result.
    cost : sequence of float, optional
        An estimate of each task's cost: the tasks are started dearest first,
        so that a pool stays busy to the end (the results keep the order of
        ``tasks``).
    on_result : callable, optional
        Called with (index of the task, its result) as each result arrives,
        before ``progress`` (to write it at once, for example).

    Returns
    -------
    list
        The results, in the order of ``tasks``.
    """
    tasks = list(tasks)
    out: list[Any] = [None] * len(tasks)
    if cost is not None and len(cost) != len(tasks):
        _v.fail("cost", f"one estimate per task ({len(tasks)})", f"{len(cost)} estimates")
    order = range(len(tasks)) if cost is None else sorted(range(len(tasks)), key=lambda i: -cost[i])
    if executor is None:
        for done, i in enumerate(order, start=1):
            out[i] = fn(*tasks[i])
            if on_result is not None:
                on_result(i, out[i])
            if progress is not None:
                progress(done, len(tasks))
        return out
    futures = {executor.submit(fn, *tasks[i]): i for i in order}
    from concurrent.futures import as_completed

    for done, f in enumerate(as_completed(futures), start=1):
        i = futures[f]
        out[i] = f.result()
        if on_result is not None:
            on_result(i, out[i])
        if progress is not None:
            progress(done, len(tasks))
    return out
