"""The book's studies computed several at once into the results cache, beside or before its notebooks.

A build executes the chapter notebooks one after the other; each computes its
study, and a study that is serial in parts (a bisection's last steps, the exact
branch's continuation, a chapter's own sweeps) leaves the other cores idle.
:func:`compute` runs the chapters' studies several at once (a process
pool of :func:`~driveline.parallel.workers` processes, or any executor: a Dask
cluster's), each storing its result in the results cache
(:mod:`driveline.cache`); the notebooks then find their studies there and only
draw and print. The results are the ones the notebooks would compute (the same
functions, the same arguments, the same cache key), so a build is unchanged by
it, number for number; the regeneration check of the test suite proves it.

A computation that several chapters share (the procedure map behind Table 3,
Table 4 and Fig. 14; the exact branch; the unsmoothed harmonic balance's
sweeps) is computed once: the first study to need it computes it, holding the
cache entry's lock, and the others wait for it and read it.

``python -m driveline compute [CHAPTER ...]`` runs it. :func:`build_book`
(``make book``, ``python -m driveline book``, the test build) runs it beside
the book's build: the notebooks start at once, in the book's order, and each
finds its study stored, waits for it while another process computes it, or
computes it itself (and the compute step, reaching it, reads it). The
notebooks' own work (a kernel, the figures) overlaps the studies' instead of
following it.
"""

from __future__ import annotations

import os
import subprocess
import sys
import tempfile
import time
from concurrent.futures import Executor
from pathlib import Path
from typing import Any, Callable, Sequence

import pandas as pd

from . import cache, parallel

__all__ = ["COST", "TIMING_FILE", "compute", "build_book"]

#: the compute step's table of times in the results folder (``python -m driveline compute`` writes it,
#: the design page shows it; a timing: never committed, never compared)
TIMING_FILE = "book_timing.csv"

#: each chapter's study from clean [s] in a build on the 2-core machine (``python -m driveline profile``
#: and the build's own times): the order the studies start in, dearest first (a chapter not listed
#: counts 1 s). Table 4 carries the cost of its bisection, cusps and exact branch, which Fig. 14 reuses.
COST: dict[str, float] = {
    "table4": 140.0, "effect": 128.0, "unsmoothed": 122.0, "why": 94.0, "table3": 59.0, "rattle": 27.0,
    "exact": 20.0, "fig14": 15.0, "fig08": 13.0, "convergence": 8.0, "ns_accuracy": 6.0, "fig13": 5.0,
    "fig07": 5.0,
}


def _study_task(name: str) -> dict[str, Any]:
    """Compute one chapter's study into the cache (the result stays there: only its time comes back)."""
    from .studies.registry import chapter

    t0 = time.perf_counter()
    chapter(name).study()
    return {"chapter": name, "seconds": time.perf_counter() - t0, "pid": os.getpid()}


def compute(chapters: Sequence[str] | None = None, workers: int | None = None,
            executor: Executor | None = None, progress: Callable[[int, int], None] | None = None
            ) -> pd.DataFrame:
    """Compute the chapters' studies into the results cache, several at once.

    Parameters
    ----------
    chapters : sequence of str, optional
        Chapter names (:data:`driveline.studies.REGISTRY`); default every chapter.
    workers : int, optional
        Local processes computing studies at once (default :func:`~driveline.parallel.workers`);
        each study keeps its own pool for its independent sweeps. Ignored with ``executor``.
    executor : concurrent.futures.Executor, optional
        Where to run the studies instead (a Dask cluster's executor,
        :func:`~driveline.parallel.dask_executor`); its workers must share this
        machine's cache folder.
    progress : callable, optional
        Called with (done, total) after each study.

    Returns
    -------
    DataFrame
        One row per chapter, in the book's order: ``chapter``, ``seconds`` (its study's wall time
        in its process, waits for a shared computation included), ``pid`` (the process that ran
        it).

    Raises
    ------
    ValueError
        For a name that is not a chapter (the message lists them), or when the
        results cache is switched off (``DRIVELINE_CACHE=0``: the notebooks
        would recompute everything).
    """
    from .studies.registry import chapters as chapters_of

    names = [c.name for c in chapters_of(chapters)]
    if not cache.enabled():
        raise ValueError(f"DRIVELINE_CACHE must be on for compute (the notebooks read the studies from "
                         f"the cache), got DRIVELINE_CACHE={os.environ.get('DRIVELINE_CACHE')!r}")
    tasks = [(n,) for n in names]
    cost = [COST.get(n, 1.0) for n in names]
    if executor is not None:
        rows = parallel.run(_study_task, tasks, executor, progress=progress, cost=cost)
    else:
        with parallel.local_executor(workers, name="workers") as ex:
            rows = parallel.run(_study_task, tasks, ex, progress=progress, cost=cost)
    return pd.DataFrame(rows, columns=["chapter", "seconds", "pid"])


def build_book(source: str | Path, path_output: str | Path | None = None, env: dict[str, str] | None = None,
               capture: bool = False, timeout: float | None = None) -> subprocess.CompletedProcess:
    """Build the book (``jupyter-book build --all``, strict) with ``python -m driveline compute`` beside it.

    Parameters
    ----------
    source : str or Path
        The book's folder (``book/``).
    path_output : str or Path, optional
        Where the site goes (``--path-output``); default the book's ``_build/``.
    env : dict, optional
        The environment of both (the results and cache folders); default this process's.
    capture : bool
        Capture both outputs (in the result's ``stdout`` and ``stderr``, the
        compute step's after the build's) instead of passing them through.
    timeout : float, optional
        Seconds the build may take (``subprocess.TimeoutExpired`` after, both stopped).

    Returns
    -------
    subprocess.CompletedProcess
        ``returncode`` 0 when both succeeded, else the build's (or the compute step's when only it
        failed). A failed build stops the compute step.
    """
    env = dict(os.environ if env is None else env)
    jb = [str(Path(sys.executable).with_name("jupyter-book")), "build", str(source), "--all", "--warningiserror",
          "--nitpick", "--keep-going"] + ([] if path_output is None else ["--path-output", str(path_output)])
    with tempfile.TemporaryFile("w+") as log:
        out = log if capture else None
        pre = subprocess.Popen([sys.executable, "-m", "driveline", "compute"], env=env, stdout=out,
                               stderr=subprocess.STDOUT if capture else None, text=True)
        try:
            res = subprocess.run(jb, env=env, capture_output=capture, text=True, timeout=timeout)
        except BaseException:
            pre.terminate()
            pre.wait()
            raise
        if res.returncode != 0:
            pre.terminate()
        pre.wait(timeout)
        log.seek(0)
        pre_out = log.read() if capture else ""
    code = res.returncode or pre.returncode
    return subprocess.CompletedProcess(jb, code, (res.stdout or "") if capture else None,
                                       ((res.stderr or "") + "\n--- compute ---\n" + pre_out) if capture else None)
